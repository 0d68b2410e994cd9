// The training crops of the learned inpainter: small undistorted perspective views cut from the
// shifted views of the synthetic data set, with holes shaped like real disocclusions (the pixels
// a shifted view sees that the capture view does not: background behind foreground edges) and a
// context that excludes the nearer foreground next to the hole, so the networks learn to extend
// the background, never the foreground (paper Sec. 4.2). Torch-free.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "eyelevel/image/image.h"

namespace eyelevel {

// One square crop of `size` x `size` pixels, row-major planes.
struct InpaintCrop {
  std::vector<uint8_t> rgb;      // 3 x 8-bit sRGB per pixel, interleaved.
  std::vector<float> depth_m;    // Radial depth in metres; +inf = sky, NaN = invalid.
  std::vector<uint8_t> context;  // 1 = known background-side pixel.
  std::vector<uint8_t> hole;     // 1 = pixel to synthesize (its ground truth is in rgb/depth_m).
  std::vector<uint8_t> edges;    // ContextDepthEdges of the context (1 = edge).
  std::vector<uint8_t> labels;   // DESIGN.md semantic class per pixel.
};

struct InpaintCropOptions {
  int size = 128;              // Crop width and height in pixels (a multiple of 32).
  int crops_per_view = 8;      // Crops cut from each shifted view.
  double min_hfov_deg = 50.0;  // Horizontal field of view drawn in [min, max], degrees.
  double max_hfov_deg = 75.0;
  int val_scenes = 8;              // The last scenes (sorted by folder) held out for validation.
  int max_scenes = 0;              // Use at most this many scenes (0 = all).
  int max_dilate_px = 2;           // Disocclusion masks are dilated by 0..max px (random per crop).
  int band_px = 16;                // Foreground search band around the hole, pixels.
  double foreground_ratio = 0.85;  // In the band, depth < ratio x the hole's median = foreground.
  double stroke_probability = 0.5;  // Chance of adding random background strokes to the hole.
  uint64_t seed = 1;                // Seeds the crop placement, dilation and strokes.

  // Throws Error on out-of-range values.
  void Check() const;
  // A one-line description of every field (stored in the cache to detect stale files).
  std::string Key() const;
};

struct InpaintCropSet {
  int size = 0;
  std::vector<InpaintCrop> train;
  std::vector<InpaintCrop> val;
  int train_scenes = 0;
  int val_scenes = 0;
  int views = 0;  // Shifted views read.
};

// Cuts the crops from every shifted view of the data set folder `data_dir` (as written by
// `eyelevel synth`). Deterministic for given options. Throws Error when the folder is missing or
// holds no shifted views with disocclusion masks.
InpaintCropSet BuildInpaintCrops(const std::filesystem::path& data_dir,
                                 const InpaintCropOptions& options);

// Writes the crops to one binary file (atomically); reads them back, or nullopt when the file is
// absent or was made with other options.
void SaveInpaintCrops(const std::filesystem::path& path, const InpaintCropSet& crops,
                      const InpaintCropOptions& options);
std::optional<InpaintCropSet> LoadInpaintCrops(const std::filesystem::path& path,
                                               const InpaintCropOptions& options);

// LoadInpaintCrops(cache) if it matches, else BuildInpaintCrops + SaveInpaintCrops.
InpaintCropSet LoadOrBuildInpaintCrops(const std::filesystem::path& data_dir,
                                       const std::filesystem::path& cache,
                                       const InpaintCropOptions& options);

// Hole metrics over a set of crops. Depth: mean |disparity error| with disparity normalised by
// the median context depth (the network's scale-free units; sky = 0) and mean absolute relative
// depth error (each pixel's capped at 1, so a few sky-far guesses do not dominate) over hole
// pixels with finite ground truth. Colour: mean absolute sRGB error per
// channel and PSNR over the hole pixels.
struct HoleMetrics {
  double depth_disp_l1 = 0.0;
  double depth_abs_rel = 0.0;
  double color_l1 = 0.0;
  double color_psnr_db = 0.0;
  int64_t hole_pixels = 0;
};

// Accumulates hole errors of one crop's prediction (depth_m or rgb may be null), and finishes.
class HoleMetricsAccumulator {
 public:
  void AddDepth(const InpaintCrop& crop, const float* predicted_depth_m);
  void AddColor(const InpaintCrop& crop, const float* predicted_rgb);  // Interleaved, [0, 1].
  HoleMetrics Finish() const;

 private:
  double disp_sum_ = 0, rel_sum_ = 0, l1_sum_ = 0, sq_sum_ = 0;
  int64_t depth_n_ = 0, rel_n_ = 0, color_n_ = 0;
};

// The Telea diffusion baseline (OpenCV cv::inpaint, INPAINT_TELEA, radius 5) on the same crops:
// every non-context pixel is filled from the context; depth is inpainted as disparity.
HoleMetrics EvaluateTeleaBaseline(const std::vector<InpaintCrop>& crops, int size);

}  // namespace eyelevel
