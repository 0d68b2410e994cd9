#include "eyelevel/image/visualize.h"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

#include "eyelevel/util/error.h"

namespace eyelevel {
namespace {

// DepthRamp's anchors, near to far, evenly spaced in t (chosen by hand: luminance falls
// monotonically from the near end, so the ramp still reads as near-to-far in grey).
constexpr std::array<Rgb, 6> kDepthAnchors{{
    {1.00f, 0.97f, 0.62f},  // near: pale yellow
    {0.99f, 0.70f, 0.25f},  // orange
    {0.90f, 0.33f, 0.22f},  // red
    {0.62f, 0.16f, 0.42f},  // purple
    {0.27f, 0.14f, 0.55f},  // indigo
    {0.05f, 0.05f, 0.25f},  // far: night blue
}};

// DESIGN.md's classes 0..10, chosen to be told apart at a glance.
constexpr std::array<Rgb, kNumSemanticClasses> kLabelColors{{
    {0.00f, 0.00f, 0.00f},  // 0 void
    {0.55f, 0.40f, 0.25f},  // 1 floor / ground
    {0.85f, 0.85f, 0.95f},  // 2 ceiling
    {0.60f, 0.60f, 0.60f},  // 3 wall
    {0.45f, 0.75f, 1.00f},  // 4 sky
    {0.95f, 0.55f, 0.10f},  // 5 furniture
    {1.00f, 0.90f, 0.20f},  // 6 object
    {0.20f, 0.70f, 0.20f},  // 7 vegetation
    {1.00f, 0.30f, 0.50f},  // 8 person
    {0.20f, 0.30f, 0.90f},  // 9 vehicle
    {0.60f, 0.20f, 0.70f},  // 10 structure
}};

constexpr Rgb kSkyColor{0.0f, 0.0f, 0.0f};
constexpr Rgb kInvalidColor{0.25f, 0.25f, 0.25f};
constexpr float kGutterGrey = 32.0f / 255.0f;

void Put(ImageF& image, int x, int y, const Rgb& c) {
  float* p = image.pixel(x, y);
  p[0] = c[0];
  p[1] = c[1];
  p[2] = c[2];
}

// Value at fraction q of the sorted `values` (which it reorders); values must be non-empty.
float Quantile(std::vector<float>& values, double q) {
  const size_t k = std::min(values.size() - 1, static_cast<size_t>(q * (values.size() - 1)));
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(k), values.end());
  return values[k];
}

}  // namespace

Rgb DepthRamp(double t) {
  if (!(t > 0.0)) return kDepthAnchors.front();
  if (t >= 1.0) return kDepthAnchors.back();
  const double s = t * (kDepthAnchors.size() - 1);
  const size_t i = static_cast<size_t>(s);
  const float f = static_cast<float>(s - static_cast<double>(i));
  const Rgb& a = kDepthAnchors[i];
  const Rgb& b = kDepthAnchors[i + 1];
  return {a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1]), a[2] + f * (b[2] - a[2])};
}

ImageF ColorizeDepth(const DepthMap& depth) {
  EL_CHECK_EQ(depth.channels(), 1);
  const int w = depth.width(), h = depth.height();
  std::vector<float> disparities;
  disparities.reserve(depth.num_pixels());
  for (float d : depth.values()) {
    if (std::isfinite(d) && d > 0.0f) disparities.push_back(1.0f / d);
  }
  ImageF out(w, h, 3, 0.0f);
  if (disparities.empty()) {
    for (int y = 0; y < h; ++y) {
      for (int x = 0; x < w; ++x) {
        const float d = depth.at(x, y);
        Put(out, x, y, d == INFINITY ? kSkyColor : kInvalidColor);
      }
    }
    return out;
  }
  // Near end = the 98th percentile of disparity, far end = the 2nd.
  const float near_disp = Quantile(disparities, 0.98);
  const float far_disp = Quantile(disparities, 0.02);
  const double span = std::max(1e-12, static_cast<double>(near_disp) - far_disp);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const float d = depth.at(x, y);
      if (d == INFINITY) {
        Put(out, x, y, kSkyColor);
      } else if (!(std::isfinite(d) && d > 0.0f)) {
        Put(out, x, y, kInvalidColor);
      } else {
        Put(out, x, y, DepthRamp((near_disp - 1.0 / d) / span));
      }
    }
  }
  return out;
}

Rgb LabelColor(uint8_t label) {
  if (label < kNumSemanticClasses) return kLabelColors[label];
  return {1.0f, 0.0f, 1.0f};
}

ImageF ColorizeLabels(const LabelMap& labels) {
  EL_CHECK_EQ(labels.channels(), 1);
  ImageF out(labels.width(), labels.height(), 3);
  for (int y = 0; y < labels.height(); ++y) {
    for (int x = 0; x < labels.width(); ++x) Put(out, x, y, LabelColor(labels.at(x, y)));
  }
  return out;
}

ImageF GreyImage(const ImageF& values) {
  EL_CHECK_EQ(values.channels(), 1);
  ImageF out(values.width(), values.height(), 3);
  for (int y = 0; y < values.height(); ++y) {
    for (int x = 0; x < values.width(); ++x) {
      const float v = values.at(x, y);
      const float g = std::isnan(v) ? 0.0f : std::clamp(v, 0.0f, 1.0f);
      Put(out, x, y, {g, g, g});
    }
  }
  return out;
}

ImageF PaintMask(const ImageF& base, const ImageU8& mask, const Rgb& color, float dim) {
  EL_CHECK_EQ(base.channels(), 3);
  EL_CHECK_EQ(mask.channels(), 1);
  EL_CHECK_EQ(base.width(), mask.width());
  EL_CHECK_EQ(base.height(), mask.height());
  ImageF out = base;
  for (int y = 0; y < base.height(); ++y) {
    for (int x = 0; x < base.width(); ++x) {
      float* p = out.pixel(x, y);
      if (mask.at(x, y) != 0) {
        Put(out, x, y, color);
      } else {
        for (int c = 0; c < 3; ++c) p[c] *= dim;
      }
    }
  }
  return out;
}

ImageU8 DilateMask(const ImageU8& mask, int radius) {
  EL_CHECK_EQ(mask.channels(), 1);
  if (radius < 0) throw Error("a mask dilation needs a radius >= 0");
  if (radius == 0) return mask;
  const int w = mask.width(), h = mask.height();
  // Separable: rows (wrapping), then columns (clamped at the poles).
  ImageU8 rows(w, h, 1, 0);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      if (mask.at(x, y) == 0) continue;
      for (int dx = -radius; dx <= radius; ++dx) rows.at(((x + dx) % w + w) % w, y) = 255;
    }
  }
  ImageU8 out(w, h, 1, 0);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      if (rows.at(x, y) == 0) continue;
      for (int yy = std::max(0, y - radius); yy <= std::min(h - 1, y + radius); ++yy) {
        out.at(x, yy) = 255;
      }
    }
  }
  return out;
}

ImageF ContactSheet(const std::vector<ImageF>& tiles, int columns, int tile_width,
                    int tile_height) {
  if (tiles.empty()) throw Error("a contact sheet needs at least one picture");
  if (columns <= 0 || tile_width <= 0 || tile_height <= 0) {
    throw Error("a contact sheet needs a positive column count and tile size");
  }
  const int n = static_cast<int>(tiles.size());
  const int cols = std::min(columns, n);
  const int rows = (n + cols - 1) / cols;
  const int g = kSheetGutterPx;
  ImageF sheet(g + cols * (tile_width + g), g + rows * (tile_height + g), 3, kGutterGrey);
  for (int i = 0; i < n; ++i) {
    const ImageF& tile = tiles[i];
    if (tile.empty()) continue;  // An empty slot stays gutter grey.
    EL_CHECK_EQ(tile.channels(), 3);
    const cv::Mat src(tile.height(), tile.width(), CV_32FC3, const_cast<float*>(tile.data()));
    cv::Mat fitted;
    const bool shrink = tile.width() >= tile_width && tile.height() >= tile_height;
    cv::resize(src, fitted, cv::Size(tile_width, tile_height), 0, 0,
               shrink ? cv::INTER_AREA : cv::INTER_LINEAR);
    const int x0 = g + (i % cols) * (tile_width + g);
    const int y0 = g + (i / cols) * (tile_height + g);
    for (int y = 0; y < tile_height; ++y) {
      const float* row = fitted.ptr<float>(y);
      std::copy(row, row + 3 * tile_width, sheet.pixel(x0, y0 + y));
    }
  }
  return sheet;
}

}  // namespace eyelevel
