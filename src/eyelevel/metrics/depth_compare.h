// Scores one depth map against a reference depth map: the metrics of depth_metrics.h, on the
// depths as given ("raw") and after median alignment, the per-image scale of monocular depth
// evaluations (Zhou et al. 2017, "Unsupervised Learning of Depth and Ego-Motion from Video",
// Sec. 4.1: the prediction is multiplied by median(truth) / median(prediction)).
#pragma once

#include <cstddef>
#include <optional>

#include "eyelevel/image/image.h"
#include "eyelevel/metrics/depth_metrics.h"
#include "eyelevel/metrics/image_metrics.h"

namespace eyelevel {

// Which pixels count and how the depth under test is brought to the reference's size.
struct DepthCompareOptions {
  // Only pixels whose reference depth is below this count (the reference's units); none = all.
  std::optional<double> max_depth;
  // Only the mask's non-zero pixels count (same size as the reference); none = all.
  MetricMask mask;
  // Relative depth jump up to which ResizeDepth interpolates when the sizes differ.
  double resize_max_relative_jump = 0.05;
};

// Metrics of depth A (under test) against reference B. Every valid pixel has the same weight:
// the means are plain means over pixels, not weighted by solid angle.
struct DepthComparison {
  DepthMetrics raw;            // A as given; RMSE in B's units.
  DepthMetrics aligned;        // A x scale; RMSE in B's units.
  double scale = 1.0;          // median(B) / median(A) over the valid pixels.
  double median_a = 0.0;       // Median of A over the valid pixels (after any resize), A's units.
  double median_b = 0.0;       // Median of B over the valid pixels, B's units.
  double max_b = 0.0;          // Largest B over the valid pixels (a far "invalid" code shows here).
  size_t valid_pixels = 0;     // Selected pixels where both depths are finite and > 0.
  size_t selected_pixels = 0;  // Pixels selected by the mask and max_depth (B finite, > 0).
  bool resized = false;        // A had another size and was resized to B's with ResizeDepth.
};

// Scores `a` against the reference `b` (one-channel depth maps). An `a` of another size with the
// same aspect ratio is resized to b's size with ResizeDepth (equirect wrap, no depth invented
// across discontinuities). A pixel is valid when both depths are finite and > 0, b < max_depth
// (if set) and the mask (if set) selects it; the median scale and both sets of metrics are taken
// over the same valid pixels. Returns nullopt when no pixel is valid. Throws Error when a map is
// empty or has several channels, the aspect ratios differ or the mask is not b's size.
std::optional<DepthComparison> CompareDepth(const DepthMap& a, const DepthMap& b,
                                            const DepthCompareOptions& options = {});

}  // namespace eyelevel
