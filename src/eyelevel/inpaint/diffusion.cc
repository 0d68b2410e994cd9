#include "eyelevel/inpaint/diffusion.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "eyelevel/inpaint/diffusion_fill.h"
#include "eyelevel/util/threads.h"

namespace eyelevel {
namespace internal {
namespace {

// Radius (pixels) of the neighbourhood each filled pixel is extrapolated from (Telea's epsilon).
constexpr int kFillRadiusPx = 5;
// Ridge on the fitted gradient, relative to the total weight (px^2): keeps fits on collinear or
// tiny neighbourhoods well posed (their gradient goes to zero) at a ~1% slope bias.
constexpr double kGradientRidge = 1e-3;
// Fewest known pixels a fit uses; below, the neighbourhood grows (doubling its radius).
constexpr int kMinSupport = 12;

bool HasHole(const InpaintRegion& region) {
  return std::any_of(region.hole.values().begin(), region.hole.values().end(),
                     [](uint8_t v) { return v != 0; });
}

// A first-order fast-marching fill in the spirit of Telea 2004 (which cv::inpaint implements,
// but in OpenCV 4.6 its float path returns noise and its 8-bit path drifts on flat input): the
// `target` pixels are visited in order of their distance to the nearest known pixel, and each
// gets the value at its centre of a weighted least-squares affine fit (value + gradient) to the
// known pixels within kFillRadiusPx, then counts as known. `values` holds `channels` floats per
// pixel; only known pixels are ever read, so nothing else can reach the result. Where fewer than
// kMinSupport known pixels lie within the radius (thin context, a target far from it), the
// radius doubles until they do. With `affine` false the fit is the weighted mean (zeroth order):
// colour uses it, since affine extrapolation from already-filled pixels compounds its gradient
// over wide holes and saturates (seen on 60-pixel LDI holes); disparity keeps the affine fit so
// planes continue.
void FirstOrderFill(int width, int height, int channels, std::vector<float>& values,
                    std::vector<uint8_t>& known, const uint8_t* target, bool affine) {
  // Visit order: distance to the nearest known pixel, then raster order.
  cv::Mat not_known(height, width, CV_8UC1);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      not_known.at<uint8_t>(y, x) = known[static_cast<size_t>(y) * width + x] ? 0 : 1;
    }
  }
  cv::Mat distance;
  cv::distanceTransform(not_known, distance, cv::DIST_L2, cv::DIST_MASK_PRECISE);
  std::vector<int> order;
  for (int i = 0; i < width * height; ++i) {
    if (target[i] && !known[static_cast<size_t>(i)]) order.push_back(i);
  }
  const float* dist = distance.ptr<float>(0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return dist[a] < dist[b]; });

  std::vector<double> sum(static_cast<size_t>(3 * channels));
  std::vector<double> weight_of_d2;  // Gaussian weight by squared distance, for `radius`.
  for (int p : order) {
    const int px = p % width;
    const int py = p / width;
    for (int radius = kFillRadiusPx;; radius *= 2) {
      if (static_cast<int>(weight_of_d2.size()) != radius * radius + 1) {
        const double sigma2 = 0.25 * radius * radius;
        weight_of_d2.resize(static_cast<size_t>(radius * radius + 1));
        for (size_t d2 = 0; d2 < weight_of_d2.size(); ++d2) {
          weight_of_d2[d2] = std::exp(-static_cast<double>(d2) / (2.0 * sigma2));
        }
      }
      // Normal equations of v = a + b dx + c dy.
      double sw = 0.0, sx = 0.0, sy = 0.0, sxx = 0.0, sxy = 0.0, syy = 0.0;
      int support = 0;
      std::fill(sum.begin(), sum.end(), 0.0);
      for (int qy = std::max(0, py - radius); qy <= std::min(height - 1, py + radius); ++qy) {
        for (int qx = std::max(0, px - radius); qx <= std::min(width - 1, px + radius); ++qx) {
          const int dx = qx - px;
          const int dy = qy - py;
          const int d2 = dx * dx + dy * dy;
          const size_t q = static_cast<size_t>(qy) * width + qx;
          if (d2 > radius * radius || !known[q]) continue;
          const double w = weight_of_d2[static_cast<size_t>(d2)];
          ++support;
          sw += w;
          sx += w * dx;
          sy += w * dy;
          sxx += w * dx * dx;
          sxy += w * dx * dy;
          syy += w * dy * dy;
          const float* v = values.data() + q * channels;
          for (int c = 0; c < channels; ++c) {
            sum[3 * c] += w * v[c];
            sum[3 * c + 1] += w * dx * v[c];
            sum[3 * c + 2] += w * dy * v[c];
          }
        }
      }
      const bool whole_image = radius > width + height;
      if (support < kMinSupport && !whole_image) continue;
      if (sw <= 0.0) break;  // Nothing known at all: the callers prevent this.
      // Solve [sw sx sy; sx sxx+r sxy; sy sxy syy+r] [a b c]' = rhs for a, by Cramer's rule.
      const double r = kGradientRidge * sw;
      const double m11 = sxx + r, m22 = syy + r;
      const double det =
          sw * (m11 * m22 - sxy * sxy) - sx * (sx * m22 - sxy * sy) + sy * (sx * sxy - m11 * sy);
      float* out = values.data() + static_cast<size_t>(p) * channels;
      for (int c = 0; c < channels; ++c) {
        const double r0 = sum[3 * c], r1 = sum[3 * c + 1], r2 = sum[3 * c + 2];
        double a = r0 / sw;
        if (affine && std::abs(det) > 1e-12 * sw * sw * sw) {
          a = (r0 * (m11 * m22 - sxy * sxy) - sx * (r1 * m22 - sxy * r2) +
               sy * (r1 * sxy - m11 * r2)) /
              det;
        }
        out[c] = static_cast<float>(a);
      }
      known[static_cast<size_t>(p)] = 1;
      break;
    }
  }
}

}  // namespace

void FillHoleDepthByDiffusion(InpaintRegion& region) {
  if (!HasHole(region)) return;
  const int w = region.width();
  const int h = region.height();
  const size_t n = region.context.num_pixels();

  // Context disparities (NaN depths and non-positive depths are unusable).
  std::vector<float> disparity(n, 0.0f);
  std::vector<uint8_t> known(n, 0);
  float min_disp = std::numeric_limits<float>::infinity();
  float max_disp = 0.0f;
  double sum_disp = 0.0;
  size_t num_known = 0;
  for (size_t i = 0; i < n; ++i) {
    const float depth_m = region.depth.data()[i];
    if (region.context.data()[i] == 0 || std::isnan(depth_m) || !(depth_m > 0.0f)) continue;
    const float d = std::isinf(depth_m) ? 0.0f : 1.0f / depth_m;
    if (!std::isfinite(d)) continue;  // Denormal depth.
    disparity[i] = d;
    known[i] = 1;
    min_disp = std::min(min_disp, d);
    max_disp = std::max(max_disp, d);
    sum_disp += d;
    ++num_known;
  }
  if (num_known == 0) {
    spdlog::debug("inpaint: region {}x{} has no context depth; hole set to {} m", w, h,
                  kFallbackFillDepthM);
    for (size_t i = 0; i < n; ++i) {
      if (region.hole.data()[i] != 0) region.depth.data()[i] = kFallbackFillDepthM;
    }
    return;
  }

  // Diffuse disparity, then clamp to a band around the context's range and convert back.
  FirstOrderFill(w, h, 1, disparity, known, region.hole.data(), true);
  const float lo = std::max(0.5f * min_disp, 1.0f / kMaxFillDepthM);
  const float hi = std::max(2.0f * max_disp, lo);
  const float mean_disp = static_cast<float>(sum_disp / static_cast<double>(num_known));
  for (size_t i = 0; i < n; ++i) {
    if (region.hole.data()[i] == 0) continue;
    float d = disparity[i];
    if (!std::isfinite(d)) d = mean_disp;
    region.depth.data()[i] = 1.0f / std::clamp(d, lo, hi);
  }
}

void FillHoleColorByDiffusion(InpaintRegion& region) {
  if (!HasHole(region)) return;
  const int w = region.width();
  const int h = region.height();
  const size_t n = region.context.num_pixels();

  std::vector<uint8_t> known(n, 0);
  size_t num_known = 0;
  for (size_t i = 0; i < n; ++i) {
    if (region.context.data()[i] == 0) continue;
    const float* rgb = region.color.data() + 3 * i;
    if (!std::isfinite(rgb[0]) || !std::isfinite(rgb[1]) || !std::isfinite(rgb[2])) continue;
    known[i] = 1;
    ++num_known;
  }
  if (num_known == 0) {
    spdlog::debug("inpaint: region {}x{} has no context colour; hole set to grey {}", w, h,
                  kFallbackFillColor);
    for (size_t i = 0; i < n; ++i) {
      if (region.hole.data()[i] == 0) continue;
      std::fill_n(region.color.data() + 3 * i, 3, kFallbackFillColor);
    }
    return;
  }

  std::vector<float> rgb(3 * n, 0.0f);
  for (size_t i = 0; i < n; ++i) {
    if (known[i]) std::copy_n(region.color.data() + 3 * i, 3, rgb.data() + 3 * i);
  }
  FirstOrderFill(w, h, 3, rgb, known, region.hole.data(), false);
  for (size_t i = 0; i < n; ++i) {
    if (region.hole.data()[i] == 0) continue;
    for (int c = 0; c < 3; ++c) {
      const float v = rgb[3 * i + c];
      region.color.data()[3 * i + c] = std::isfinite(v) ? std::clamp(v, 0.0f, 1.0f) : 0.5f;
    }
  }
}

void FillHolesDepthByDiffusion(std::span<InpaintRegion> regions) {
  for (const InpaintRegion& region : regions) region.Check();
  ParallelFor(0, static_cast<int64_t>(regions.size()),
              [&](int64_t i) { FillHoleDepthByDiffusion(regions[static_cast<size_t>(i)]); });
}

}  // namespace internal

namespace {

// Fast-marching fill of disparity (affine) and colour (weighted mean); regions run in parallel.
class DiffusionInpainter final : public Inpainter {
 public:
  std::string_view name() const override { return "diffusion"; }

  void InpaintDepth(std::span<InpaintRegion> regions) const override {
    internal::FillHolesDepthByDiffusion(regions);
  }

  void InpaintColor(std::span<InpaintRegion> regions) const override {
    for (const InpaintRegion& region : regions) region.Check();
    ParallelFor(0, static_cast<int64_t>(regions.size()), [&](int64_t i) {
      internal::FillHoleColorByDiffusion(regions[static_cast<size_t>(i)]);
    });
  }
};

}  // namespace

std::unique_ptr<Inpainter> MakeDiffusionInpainter(const InpainterOptions& options) {
  options.Check();
  return std::make_unique<DiffusionInpainter>();
}

}  // namespace eyelevel
