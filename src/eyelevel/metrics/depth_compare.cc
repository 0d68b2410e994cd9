#include "eyelevel/metrics/depth_compare.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "eyelevel/image/resample.h"
#include "eyelevel/util/error.h"

namespace eyelevel {
namespace {

std::string SizeString(int width, int height) {
  return std::to_string(width) + "x" + std::to_string(height);
}

bool ValidDepth(float d) { return std::isfinite(d) && d > 0.0f; }

// Median of `values` (reordered); the mean of the two middle values for an even count.
double Median(std::vector<float>& values) {
  EL_CHECK(!values.empty());
  const size_t mid = values.size() / 2;
  std::nth_element(values.begin(), values.begin() + static_cast<ptrdiff_t>(mid), values.end());
  const double upper = values[mid];
  if (values.size() % 2 == 1) return upper;
  const double lower =
      *std::max_element(values.begin(), values.begin() + static_cast<ptrdiff_t>(mid));
  return 0.5 * (lower + upper);
}

}  // namespace

std::optional<DepthComparison> CompareDepth(const DepthMap& a, const DepthMap& b,
                                            const DepthCompareOptions& options) {
  // Check the inputs
  if (a.empty() || b.empty()) throw Error("depth compare: a depth map is empty");
  if (a.channels() != 1 || b.channels() != 1) {
    throw Error("depth compare: expected one-channel depth maps, got " +
                std::to_string(a.channels()) + " and " + std::to_string(b.channels()) +
                " channels");
  }
  if (static_cast<int64_t>(a.width()) * b.height() !=
      static_cast<int64_t>(a.height()) * b.width()) {
    throw Error("depth compare: the depth under test is " + SizeString(a.width(), a.height()) +
                " but the reference is " + SizeString(b.width(), b.height()) +
                " (different aspect ratios, so one cannot be resized to the other)");
  }
  const ImageU8* mask = options.mask.mask;
  if (mask != nullptr &&
      (mask->width() != b.width() || mask->height() != b.height() || mask->channels() != 1)) {
    throw Error("depth compare: the mask is " + SizeString(mask->width(), mask->height()) +
                " but the reference depth is " + SizeString(b.width(), b.height()));
  }
  if (options.max_depth && !(*options.max_depth > 0.0)) {
    throw Error("depth compare: the maximum depth must be positive (got " +
                std::to_string(*options.max_depth) + ")");
  }

  // Bring A to B's size
  DepthComparison result;
  result.resized = a.width() != b.width() || a.height() != b.height();
  DepthMap resized;
  if (result.resized) {
    resized = ResizeDepth(a, b.width(), b.height(), options.resize_max_relative_jump);
  }
  const DepthMap& a_at_b = result.resized ? resized : a;

  // Select the valid pixels and collect their depths for the medians
  ImageU8 valid(b.width(), b.height(), 1, 0);
  std::vector<float> a_values, b_values;
  const size_t n = b.num_pixels();
  for (size_t i = 0; i < n; ++i) {
    if (mask != nullptr && mask->values()[i] == 0) continue;
    const float bi = b.values()[i];
    if (!ValidDepth(bi) || (options.max_depth && !(bi < *options.max_depth))) continue;
    ++result.selected_pixels;
    const float ai = a_at_b.values()[i];
    if (!ValidDepth(ai)) continue;
    valid.values()[i] = 1;
    result.max_b = std::max(result.max_b, static_cast<double>(bi));
    a_values.push_back(ai);
    b_values.push_back(bi);
  }
  result.valid_pixels = a_values.size();
  if (result.valid_pixels == 0) return std::nullopt;

  // Median alignment: A x median(B) / median(A)
  result.median_a = Median(a_values);
  result.median_b = Median(b_values);
  result.scale = result.median_b / result.median_a;
  DepthMap aligned = a_at_b;
  for (float& v : aligned.values()) v = static_cast<float>(v * result.scale);

  // Metrics over the same valid pixels, raw and aligned
  const MetricMask valid_mask{&valid};
  DepthErrorSums raw_sums, aligned_sums;
  raw_sums.Add(a_at_b, b, valid_mask);
  aligned_sums.Add(aligned, b, valid_mask);
  result.raw = FinishDepthMetrics(raw_sums);
  result.aligned = FinishDepthMetrics(aligned_sums);
  return result;
}

}  // namespace eyelevel
