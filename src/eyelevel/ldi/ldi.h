// The omnidirectional layered depth image (paper Sec. 4.2, after Shih et al. 2020): per equirect
// pixel a list of samples (colour, radial depth, label), each linked to at most one sample in
// each of the four pixel directions. The captured panorama is layer 0 (one sample per pixel,
// samples [0, W H) in row-major order); inpainted samples behind depth edges are appended as
// further layers. Links wrap across the +-180 degree seam, and "up" from row 0 ("down" from row
// H - 1) crosses the pole to column x + W/2 of the same row, so every meridian pair forms a
// closed loop. Links are symmetric: a links to b exactly when b links to a.
#pragma once

#include <array>
#include <cstdint>
#include <utility>
#include <vector>

#include "eyelevel/image/image.h"
#include "eyelevel/ldi/discontinuities.h"

namespace eyelevel {

struct LdiSample {
  std::array<float, 3> rgb{};  // Colour in the LDI's encoding.
  float depth_m = 0.0f;        // Radial depth from the capture eye; +inf = sky.
  int32_t x = 0;               // Pixel column.
  int32_t y = 0;               // Pixel row.
  uint8_t label = 0;           // DESIGN.md semantic class (0 when unknown).
  uint8_t layer = 0;           // 0 = captured; k > 0 = the k-th inpainted sample here.
  // Coverage of the background pixel across a cut up / down link by this (foreground) sample,
  // 0..kMatteMax, estimated at build time from the anti-aliased edge; kNoMatte when unknown.
  std::array<uint8_t, 2> matte{255, 255};
  std::array<int32_t, 4> link{-1, -1, -1, -1};  // Neighbour sample per LinkDir, or -1.
};

inline constexpr int32_t kNoSample = -1;
inline constexpr uint8_t kNoMatte = 255;
inline constexpr uint8_t kMatteMax = 254;

class Ldi {
 public:
  Ldi() = default;

  // One fully connected layer from a panorama: colour (3 channels), radial depth (NaN / inf =
  // sky, stored as +inf) and optional labels (empty = unknown). Sky samples link only to sky
  // samples and finite ones only to finite ones. Width must be even.
  static Ldi FromImage(const ImageF& color, ColorEncoding encoding, const DepthMap& depth,
                       const LabelMap& labels);

  // An LDI with the given size and no samples (used when loading).
  Ldi(int width, int height, ColorEncoding encoding);

  int width() const { return width_; }
  int height() const { return height_; }
  ColorEncoding encoding() const { return encoding_; }
  const std::vector<LdiSample>& samples() const { return samples_; }
  size_t num_samples() const { return samples_.size(); }
  const LdiSample& sample(int32_t i) const { return samples_[i]; }
  LdiSample& sample(int32_t i) { return samples_[i]; }
  // Number of layers (1 + the highest layer index).
  int num_layers() const { return num_layers_; }

  // Appends a sample (its links are ignored and start empty) and returns its index. Samples
  // must be added in increasing layer order per pixel.
  int32_t AddSample(LdiSample sample);

  // The pixel next to (x, y) in direction `dir` (seam wrap; pole crossing to x + W/2).
  std::pair<int, int> Neighbor(int x, int y, LinkDir dir) const;
  // The direction that leads back from Neighbor(x, y, dir) to (x, y).
  LinkDir BackDir(int y, LinkDir dir) const;

  // Links sample a to b in direction `dir` and b back to a; b must be at Neighbor(a, dir).
  void Link(int32_t a, LinkDir dir, int32_t b);
  // Removes the link of a in direction `dir` and its reverse.
  void Unlink(int32_t a, LinkDir dir);

  // Cuts the layer-0 links marked in `cuts` (per pixel LinkBit masks, symmetric).
  void CutLinks(const ImageU8& cuts);

  // Reorders the inpainted samples by (layer, row, column) and remaps their links, so equal LDIs
  // have equal sample orders (what saving and loading produces).
  void Canonicalize();

  // Checks the invariants (link symmetry, neighbours at adjacent pixels, layer order); throws
  // Error describing the first violation.
  void Validate() const;

  // Samples of every pixel: for pixel p = y W + x, the sample indices
  // PixelSamples()[offsets[p] .. offsets[p + 1]), in layer order.
  struct PixelIndex {
    std::vector<int32_t> offsets;
    std::vector<int32_t> samples;
  };
  PixelIndex BuildPixelIndex() const;

 private:
  int width_ = 0;
  int height_ = 0;
  ColorEncoding encoding_ = ColorEncoding::kSrgb;
  int num_layers_ = 0;
  std::vector<LdiSample> samples_;
};

}  // namespace eyelevel
