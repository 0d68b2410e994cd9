// Depth discontinuities of an equirect depth map with semantic guidance (paper Sec. 4.2,
// "Multi-layer inpainting"): depth is sharpened, neighbour pairs with a large disparity jump and
// a change of semantic class or instance are cut, the cut pixels are linked into local edges by
// connected components (wrapping across the +-180 degree seam) that never merge across a
// discontinuity, and edges shorter than `min_edge_px` are dropped.
#pragma once

#include <cstdint>
#include <vector>

#include "eyelevel/image/image.h"

namespace eyelevel {

// Directions of the four pixel links. Up from row 0 and down from row H - 1 cross the pole to
// column x + W/2 of the same row (W is even).
enum LinkDir : uint8_t { kLinkRight = 0, kLinkLeft = 1, kLinkUp = 2, kLinkDown = 3 };
inline constexpr int kNumLinkDirs = 4;
inline constexpr uint8_t LinkBit(LinkDir d) { return static_cast<uint8_t>(1u << d); }
// The opposite direction within the image (over a pole, "up" leads back "up": see Ldi::BackDir).
inline constexpr LinkDir OppositeLinkDir(LinkDir d) {
  return d == kLinkRight  ? kLinkLeft
         : d == kLinkLeft ? kLinkRight
         : d == kLinkUp   ? kLinkDown
                          : kLinkUp;
}

struct DiscontinuityOptions {
  // Two neighbours are a depth discontinuity when the disparity jump |1/d_a - 1/d_b| exceeds
  // this fraction of the larger disparity (0.1 = the far side is >= 11% farther).
  double min_disparity_jump = 0.10;
  // ... and the jump exceeds this absolute disparity (1/m), so far-away texture is not cut.
  double min_disparity_abs = 0.02;
  // A jump whose relative disparity change exceeds this is cut even where class and instance
  // agree (self-occlusion, stacked objects of one class); 0 = always apply the semantic test.
  double unguided_disparity_jump = 0.0;
  // Edges with fewer pixels than this are dropped (the paper: ten pixels).
  int min_edge_px = 10;
  // Half-size of the bilateral median filter that sharpens depth before the test (0 = off).
  int median_radius_px = 2;
  // Relative depth range of the bilateral median's window: neighbours farther than this ratio
  // from the centre are ignored, so edges stay sharp.
  double median_range = 0.05;
  // When labels are given, a jump is cut only if the class (or instance, when given) changes.
  // Depth-only fallback when false or when no labels are given.
  bool use_semantics = true;
  // With a boundary map (the depth network's occlusion-boundary head): a jump also passes the
  // semantic test where either pixel's boundary probability is at least this, so an occlusion
  // between two things of one class (a chair before a table) is cut when the network saw it.
  double boundary_threshold = 0.5;

  // Throws Error on out-of-range values.
  void Check() const;
};

// One linked local edge: the foreground-side pixels of a set of cut links.
struct DepthEdge {
  std::vector<int32_t> pixels;      // Foreground pixel indices y * W + x, sorted ascending.
  float foreground_depth_m = 0.0f;  // Median depth of the foreground pixels.
  float background_depth_m = 0.0f;  // Median depth of the background neighbours across the cut
                                    // (+inf when the background is sky).
};

struct Discontinuities {
  DepthMap depth;          // The sharpened depth used for the test (metres; NaN/inf = sky).
  ImageU8 cuts;            // Per pixel, LinkBit mask of its cut links; symmetric (a's cut to b
                           // implies b's cut to a). Only links of kept edges are cut. Links across
                           // the seam can be cut; links across a pole never are.
  Image<int32_t> edge_id;  // Index into `edges` for foreground-side edge pixels, else -1.
  std::vector<DepthEdge> edges;  // Kept edges, sorted by decreasing parallax
                                 // (1/foreground - 1/background disparity).
};

// Finds the discontinuities of `depth` (radial metres; NaN / inf = sky). A finite pixel next to
// sky is always a discontinuity with the sky as its background (no semantic test). `labels`
// (DESIGN.md classes), `instances` and `boundary` (occlusion-boundary probabilities in [0, 1])
// may be null or empty; when given they must have the depth's size. The boundary map only
// matters with labels and use_semantics (it widens the semantic test). Deterministic.
Discontinuities FindDiscontinuities(const DepthMap& depth, const LabelMap* labels,
                                    const ImageU16* instances, const DiscontinuityOptions& options,
                                    const ImageF* boundary = nullptr);

// The bilateral median filter used above: each finite pixel becomes the median of the finite
// pixels within `radius` (wrapping horizontally) whose depth is within `range` (relative) of it.
// The window is clamped at the top and bottom rows; the median of an even count is the upper of
// the two middle values, so the result is always one of the input depths. NaN / inf pixels are
// kept. Throws Error for radius < 0, a negative or non-finite range, or more than one channel.
DepthMap BilateralMedian(const DepthMap& depth, int radius, double range);

}  // namespace eyelevel
