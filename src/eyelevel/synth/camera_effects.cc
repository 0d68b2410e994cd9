#include "eyelevel/synth/camera_effects.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "eyelevel/geometry/sphere.h"
#include "eyelevel/image/io.h"
#include "eyelevel/util/error.h"
#include "eyelevel/util/threads.h"

namespace eyelevel {
namespace {

// Rows are processed in parallel chunks of this many; every row writes only its own pixels, so
// the result does not depend on the thread count.
constexpr int64_t kRowGrain = 8;

// Angular distance from the seam over which lens B's misalignment fades out.
constexpr double kShiftFadeRad = 20.0 * kPi / 180.0;

// Share of the noise variance common to the three channels (luma); the rest is per channel.
constexpr float kNoiseLumaShare = 0.75f;

float Smoothstep(float t) {
  t = std::clamp(t, 0.0f, 1.0f);
  return t * t * (3.0f - 2.0f * t);
}

// ---------------------------------------------------------------------------------------------
// sRGB transfer through tables: std::pow per value costs more than every effect together.

constexpr int kLutSize = 4096;

struct TransferTables {
  // SrgbToLinear at v = i / kLutSize.
  std::array<float, kLutSize + 1> to_linear;
  // The power branch of LinearToSrgb at linear = t^2, t = i / kLutSize (uniform in the square root
  // of the linear value, where the curve is smooth enough for linear interpolation).
  std::array<float, kLutSize + 1> to_srgb;

  TransferTables() {
    for (int i = 0; i <= kLutSize; ++i) {
      const double t = static_cast<double>(i) / kLutSize;
      to_linear[i] = SrgbToLinear(static_cast<float>(t));
      to_srgb[i] = static_cast<float>(1.055 * std::pow(t, 2.0 / 2.4) - 0.055);
    }
  }
};

const TransferTables& Tables() {
  static const TransferTables tables;
  return tables;
}

float Interpolate(const std::array<float, kLutSize + 1>& table, float t) {
  const float f = t * kLutSize;
  const int i = std::min(static_cast<int>(f), kLutSize - 1);
  const float a = f - static_cast<float>(i);
  return table[i] + a * (table[i + 1] - table[i]);
}

// sRGB value in [0, 1] to linear light; values outside [0, 1] go through the exact formula.
float ToLinear(const TransferTables& tables, float v) {
  if (!(v >= 0.0f && v <= 1.0f)) return SrgbToLinear(v);
  return Interpolate(tables.to_linear, v);
}

// Linear light to sRGB, clamped to [0, 1].
float ToSrgb(const TransferTables& tables, float v) {
  if (!(v > 0.0031308f)) return std::max(v, 0.0f) * 12.92f;
  if (v >= 1.0f) return 1.0f;
  return Interpolate(tables.to_srgb, std::sqrt(v));
}

ImageF ToLinearImage(const ImageF& srgb) {
  const TransferTables& tables = Tables();
  ImageF out(srgb.width(), srgb.height(), 3);
  const int64_t row_values = static_cast<int64_t>(srgb.width()) * 3;
  ParallelFor(
      0, srgb.height(),
      [&](int64_t y) {
        const float* in = srgb.data() + y * row_values;
        float* o = out.data() + y * row_values;
        for (int64_t i = 0; i < row_values; ++i) o[i] = ToLinear(tables, in[i]);
      },
      kRowGrain);
  return out;
}

void ToSrgbInPlace(ImageF& image) {
  const TransferTables& tables = Tables();
  const int64_t row_values = static_cast<int64_t>(image.width()) * 3;
  ParallelFor(
      0, image.height(),
      [&](int64_t y) {
        float* row = image.data() + y * row_values;
        for (int64_t i = 0; i < row_values; ++i) row[i] = ToSrgb(tables, row[i]);
      },
      kRowGrain);
}

// ---------------------------------------------------------------------------------------------
// Optics: lateral chromatic aberration and vignetting.

// Floor of a value well inside the int range (std::floor is a library call without SSE4.1).
inline int FloorInt(double v) {
  const int i = static_cast<int>(v);
  return i > v ? i - 1 : i;
}

// Pixel (x, y) of an equirect image, where (x, y) may lie outside it: columns wrap, rows beyond
// the top or bottom continue over the pole half a turn away (the rules of SampleEquirectBilinear).
const float* WrappedPixel(const ImageF& image, int x, int y) {
  const int w = image.width(), h = image.height();
  if (y < 0) {
    y = -y - 1;
    x += w / 2;
  } else if (y >= h) {
    y = 2 * h - 1 - y;
    x += w / 2;
  }
  return image.pixel(WrapColumn(x, w), std::clamp(y, 0, h - 1));
}

// The four bilinear taps around pixel-index coordinates (x, y) of a 3-channel image, in the order
// (x0, y0), (x0 + 1, y0), (x0, y0 + 1), (x0 + 1, y0 + 1), and the weights along x and y. Inlined,
// with a fast path inside the image: the aberration takes two samples per pixel.
struct BilinearTaps {
  const float* tap[4];
  float ax, ay;
};

inline BilinearTaps Taps(const ImageF& image, double x, double y) {
  const int w = image.width(), h = image.height();
  const int x0 = FloorInt(x), y0 = FloorInt(y);
  BilinearTaps t;
  t.ax = static_cast<float>(x - x0);
  t.ay = static_cast<float>(y - y0);
  if (x0 >= 0 && x0 + 1 < w && y0 >= 0 && y0 + 1 < h) {
    t.tap[0] = image.pixel(x0, y0);
    t.tap[1] = t.tap[0] + 3;
    t.tap[2] = t.tap[0] + static_cast<size_t>(w) * 3;
    t.tap[3] = t.tap[2] + 3;
  } else {
    t.tap[0] = WrappedPixel(image, x0, y0);
    t.tap[1] = WrappedPixel(image, x0 + 1, y0);
    t.tap[2] = WrappedPixel(image, x0, y0 + 1);
    t.tap[3] = WrappedPixel(image, x0 + 1, y0 + 1);
  }
  return t;
}

inline float Lerp2(const BilinearTaps& t, int c) {
  const float top = t.tap[0][c] + t.ax * (t.tap[1][c] - t.tap[0][c]);
  const float bottom = t.tap[2][c] + t.ax * (t.tap[3][c] - t.tap[2][c]);
  return top + t.ay * (bottom - top);
}

// Bilinear sample of channel c of a 3-channel image.
inline float SampleChannel(const ImageF& image, double x, double y, int c) {
  return Lerp2(Taps(image, x, y), c);
}

// Bilinear sample of all three channels.
inline void SamplePixel(const ImageF& image, double x, double y, float* out) {
  const BilinearTaps t = Taps(image, x, y);
  for (int c = 0; c < 3; ++c) out[c] = Lerp2(t, c);
}

// Per pixel of one octant of the sphere (lens A, longitude in [0, 90] deg, latitude >= 0): the
// offsets in pixels from the pixel to its red and blue samples, and the vignetting factor. The
// other seven octants are mirror images (longitude -> -longitude, latitude -> -latitude, and
// longitude -> 180 deg - longitude, which swaps the lenses), under which the offsets change sign.
struct OpticsTap {
  float red_dx = 0.0f, red_dy = 0.0f;
  float blue_dx = 0.0f, blue_dy = 0.0f;
  float vignette = 1.0f;
};

// Offset (in pixels, x wrapped to [-W/2, W/2)) from pixel (x, y) with direction `d` to the
// direction at angle theta * (1 + stretch) from lens A's axis (-Z) at the same azimuth.
void AberrationOffset(const Eigen::Vector3d& d, double x, double y, double theta, double stretch,
                      int width, int height, float* dx, float* dy) {
  const double c = -d.z();                    // cos theta.
  const double s = std::hypot(d.x(), d.y());  // sin theta.
  const double delta = theta * stretch;       // Rotation away from the axis.
  // d' = cos(delta) d + sin(delta) t, with t = (c d - axis) / s the unit tangent pointing away
  // from the axis; sin(delta) / s tends to `stretch` at the axis.
  const double q = s > 1e-12 ? std::sin(delta) / s : stretch;
  const Eigen::Vector3d axis(0.0, 0.0, -1.0);
  const Eigen::Vector3d moved = std::cos(delta) * d + q * (c * d - axis);
  const PixelCoord p = DirectionToEquirectPixel(moved, width, height);
  double ox = p.x - x;
  ox -= width * std::floor(ox / width + 0.5);
  *dx = static_cast<float>(ox);
  *dy = static_cast<float>(p.y - y);
}

// Writes the result to `out` (lin's shape).
void ApplyOptics(const ImageF& lin, const CameraEffects& effects, const EquirectRays& rays,
                 ImageF& out) {
  const int w = lin.width(), h = lin.height();
  const int half_w = w / 2;
  const int table_w = (half_w + 1) / 2, table_h = (h + 1) / 2;
  const double a = effects.aberration;

  // Octant table, lens A's frame
  std::vector<OpticsTap> table(static_cast<size_t>(table_w) * table_h);
  ParallelFor(
      0, table_h,
      [&](int64_t ys) {
        const int y = static_cast<int>(ys);
        for (int xs = 0; xs < table_w; ++xs) {
          const int x = half_w + xs;
          const Eigen::Vector3d d = rays.Direction(x, y);
          const double theta = std::acos(std::clamp(-d.z(), -1.0, 1.0));
          OpticsTap& tap = table[static_cast<size_t>(y) * table_w + xs];
          const double r = theta / (kPi / 2);
          tap.vignette =
              static_cast<float>(std::max(0.0, 1.0 - effects.vignetting * r * r * r * r));
          if (a > 0.0) {
            AberrationOffset(d, x, y, theta, a, w, h, &tap.red_dx, &tap.red_dy);
            AberrationOffset(d, x, y, theta, -a, w, h, &tap.blue_dx, &tap.blue_dy);
          }
        }
      },
      kRowGrain);

  // Resample red and blue, scale all channels
  ParallelFor(
      0, h,
      [&](int64_t y64) {
        const int y = static_cast<int>(y64);
        int ys = y;
        float sign_y = 1.0f;
        if (y >= table_h) {
          ys = h - 1 - y;
          sign_y = -1.0f;
        }
        for (int x = 0; x < w; ++x) {
          int xs = x - half_w;
          float sign_x = 1.0f;
          if (x < half_w) {
            xs = half_w - 1 - x;
            sign_x = -1.0f;
          }
          if (xs >= table_w) {  // Lens B: mirror of lens A about longitude 90 deg.
            xs = half_w - 1 - xs;
            sign_x = -sign_x;
          }
          const OpticsTap& tap = table[static_cast<size_t>(ys) * table_w + xs];
          const float* in = lin.pixel(x, y);
          float* o = out.pixel(x, y);
          float red = in[0], blue = in[2];
          if (a > 0.0) {
            red = SampleChannel(lin, x + sign_x * tap.red_dx, y + sign_y * tap.red_dy, 0);
            blue = SampleChannel(lin, x + sign_x * tap.blue_dx, y + sign_y * tap.blue_dy, 2);
          }
          o[0] = red * tap.vignette;
          o[1] = in[1] * tap.vignette;
          o[2] = blue * tap.vignette;
        }
      },
      kRowGrain);
}

// ---------------------------------------------------------------------------------------------
// Sensor noise.

uint64_t Mix64(uint64_t z) {
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

// Approximately standard normal value from 64 random bits: the sum of four 16-bit uniforms
// (Irwin-Hall), centred and scaled to unit variance.
float GaussianFromBits(uint64_t bits) {
  const float sum = static_cast<float>(bits & 0xFFFF) + static_cast<float>((bits >> 16) & 0xFFFF) +
                    static_cast<float>((bits >> 32) & 0xFFFF) + static_cast<float>(bits >> 48);
  constexpr float kScale = 1.7320508f / 65536.0f;  // sqrt(12 / 4) / 65536.
  return (sum - 4.0f * 32767.5f) * kScale;
}

// Counter-based: the noise of a pixel depends only on the seed and the pixel's index.
void ApplyNoise(ImageF& lin, const CameraEffects& effects) {
  const int w = lin.width();
  const uint64_t key = Mix64(effects.seed ^ 0x6E6F697365ull);
  const float shot = effects.shot_noise;
  const float read_var = effects.read_noise * effects.read_noise;
  const float luma = std::sqrt(kNoiseLumaShare), chroma = std::sqrt(1.0f - kNoiseLumaShare);
  ParallelFor(
      0, lin.height(),
      [&](int64_t y) {
        for (int x = 0; x < w; ++x) {
          const uint64_t counter = (static_cast<uint64_t>(y) * w + x) * 4;
          float g[4];
          for (int k = 0; k < 4; ++k) {
            g[k] = GaussianFromBits(Mix64(key + (counter + k + 1) * 0x9E3779B97F4A7C15ull));
          }
          float* p = lin.pixel(x, static_cast<int>(y));
          for (int c = 0; c < 3; ++c) {
            const float sigma = std::sqrt(shot * std::max(p[c], 0.0f) + read_var);
            p[c] += sigma * (luma * g[3] + chroma * g[c]);
          }
        }
      },
      kRowGrain);
}

// ---------------------------------------------------------------------------------------------
// Stitching seam.

// Calls f(begin, end) for the runs of columns within `half_px` columns of longitude -90 and +90
// deg: two runs inside [0, W), or the whole row when they would meet.
template <typename F>
void ForSeamRuns(int w, int half_px, F&& f) {
  if (4 * half_px + 4 >= w) {
    f(0, w);
    return;
  }
  for (const int centre : {w / 4, (3 * w) / 4}) f(centre - half_px, centre + half_px + 1);
}

// acc[i] += weight * src[i] for i in [0, n): a loop the compiler vectorises.
void AddScaled(float* acc, const float* src, float weight, int n) {
  for (int i = 0; i < n; ++i) acc[i] += weight * src[i];
}

// Blends `lin` toward its Gaussian blur (sigma `sigma_px`; wrapping in longitude, continuing over
// the poles) with a weight falling smoothly from 1 on the seam to 0 at `half_band` radians from
// it. Only what the band needs is blurred, by a separable pass over the runs of columns each row
// needs; `scratch` (any content, lin's shape) holds the horizontal pass.
void BlendSeamBlur(ImageF& lin, ImageF& scratch, double sigma_px, double half_band,
                   const EquirectRays& rays) {
  const int w = lin.width(), h = lin.height();
  const int radius = std::max(1, static_cast<int>(std::ceil(3.0 * sigma_px)));
  std::vector<float> kernel(2 * radius + 1);
  double total = 0.0;
  for (int k = -radius; k <= radius; ++k) total += std::exp(-0.5 * k * k / (sigma_px * sigma_px));
  for (int k = -radius; k <= radius; ++k) {
    kernel[k + radius] = static_cast<float>(std::exp(-0.5 * k * k / (sigma_px * sigma_px)) / total);
  }
  const double sin_half = std::sin(half_band);

  // Columns needed per row
  // band_px: half-width (columns) of the band around each seam meridian; need_px: the same for the
  // rows the vertical pass reads, which near a pole continue half a turn away (whole rows).
  std::vector<int> band_px(h), need_px(h);
  for (int y = 0; y < h; ++y) {
    const double c = rays.cos_lat(y);
    band_px[y] =
        c <= sin_half ? w : static_cast<int>(std::ceil(std::asin(sin_half / c) * w / kTwoPi)) + 1;
  }
  for (int y = 0; y < h; ++y) {
    int m = 0;
    for (int yy = std::max(0, y - radius); yy <= std::min(h - 1, y + radius); ++yy) {
      m = std::max(m, band_px[yy]);
    }
    need_px[y] = (y < radius || y >= h - radius) ? w : m;
  }

  // Horizontal pass, into scratch
  ParallelFor(
      0, h,
      [&](int64_t y64) {
        const int y = static_cast<int>(y64);
        std::vector<float> source;
        ForSeamRuns(w, need_px[y], [&](int begin, int end) {
          const int n = end - begin;
          source.resize(3 * static_cast<size_t>(n + 2 * radius));
          for (int i = 0; i < n + 2 * radius; ++i) {
            const float* p = lin.pixel(WrapColumn(begin - radius + i, w), y);
            std::copy(p, p + 3, source.data() + 3 * i);
          }
          float* acc = scratch.pixel(begin, y);
          std::fill(acc, acc + 3 * n, 0.0f);
          for (int k = 0; k <= 2 * radius; ++k)
            AddScaled(acc, source.data() + 3 * k, kernel[k], 3 * n);
        });
      },
      kRowGrain);

  // Vertical pass, blended into the band
  ParallelFor(
      0, h,
      [&](int64_t y64) {
        const int y = static_cast<int>(y64);
        std::vector<float> acc, over_pole;
        ForSeamRuns(w, band_px[y], [&](int begin, int end) {
          const int n = end - begin;
          acc.assign(3 * static_cast<size_t>(n), 0.0f);
          for (int k = -radius; k <= radius; ++k) {
            const int yy = y + k;
            const float* row = nullptr;
            if (yy >= 0 && yy < h) {
              row = scratch.pixel(begin, yy);
            } else {  // Over the pole, half a turn away.
              const int ry = std::clamp(yy < 0 ? -yy - 1 : 2 * h - 1 - yy, 0, h - 1);
              over_pole.resize(3 * static_cast<size_t>(n));
              for (int i = 0; i < n; ++i) {
                const float* p = scratch.pixel(WrapColumn(begin + i + w / 2, w), ry);
                std::copy(p, p + 3, over_pole.data() + 3 * i);
              }
              row = over_pole.data();
            }
            AddScaled(acc.data(), row, kernel[k + radius], 3 * n);
          }
          for (int i = 0; i < n; ++i) {
            const int x = begin + i;
            const double dz = std::abs(rays.cos_lat(y) * rays.cos_lon(x));
            if (dz >= sin_half) continue;
            const float blend = 1.0f - Smoothstep(static_cast<float>(std::asin(dz) / half_band));
            float* p = lin.pixel(x, y);
            for (int c = 0; c < 3; ++c) p[c] += blend * (acc[3 * i + c] - p[c]);
          }
        });
      },
      kRowGrain);
}

// Signed angle (radians) from the seam's great circle (the z = 0 plane), positive on lens B's side.
double SeamAngle(const EquirectRays& rays, int x, int y) {
  return std::asin(std::clamp(-rays.cos_lat(y) * rays.cos_lon(x), -1.0, 1.0));
}

// `scratch`: an image of lin's shape whose content does not matter.
void ApplySeam(ImageF& lin, ImageF& scratch, const CameraEffects& effects,
               const EquirectRays& rays) {
  const int w = lin.width(), h = lin.height();
  const double half_band = DegToRad(effects.seam_width_deg) / 2;

  // Shift lens B's side, fading out away from the seam
  if (effects.seam_shift_x_px != 0.0f || effects.seam_shift_y_px != 0.0f) {
    std::copy(lin.values().begin(), lin.values().end(), scratch.values().begin());
    const ImageF& source = scratch;
    const double max_dz = std::sin(kShiftFadeRad);
    ParallelFor(
        0, h,
        [&](int64_t y64) {
          const int y = static_cast<int>(y64);
          for (int x = 0; x < w; ++x) {
            const double dz = -rays.cos_lat(y) * rays.cos_lon(x);
            if (dz <= 0.0 || dz >= max_dz) continue;
            const double f = 1.0 - Smoothstep(static_cast<float>(std::asin(dz) / kShiftFadeRad));
            SamplePixel(source, x - f * effects.seam_shift_x_px, y - f * effects.seam_shift_y_px,
                        lin.pixel(x, y));
          }
        },
        kRowGrain);
  }

  // Blend toward a blurred copy across the band
  if (half_band > 0.0 && effects.seam_blur_px > 0.0f) {
    BlendSeamBlur(lin, scratch, effects.seam_blur_px, half_band, rays);
  }

  // Brightness step between the lenses, blended over the band
  if (effects.seam_gain != 1.0f) {
    const double half_blend = std::max(half_band, DegToRad(1.0));
    const double max_dz = std::sin(half_blend);
    const float step = effects.seam_gain - 1.0f;
    ParallelFor(
        0, h,
        [&](int64_t y64) {
          const int y = static_cast<int>(y64);
          for (int x = 0; x < w; ++x) {
            const double dz = -rays.cos_lat(y) * rays.cos_lon(x);
            if (dz <= -max_dz) continue;
            const float s = dz >= max_dz
                                ? 1.0f
                                : Smoothstep(static_cast<float>(
                                      (SeamAngle(rays, x, y) + half_blend) / (2 * half_blend)));
            const float gain = 1.0f + step * s;
            float* p = lin.pixel(x, y);
            for (int c = 0; c < 3; ++c) p[c] *= gain;
          }
        },
        kRowGrain);
  }
}

// ---------------------------------------------------------------------------------------------
// Tripod at the nadir.

void ApplyTripod(ImageF& lin, const CameraEffects& effects, const EquirectRays& rays) {
  const int w = lin.width(), h = lin.height();
  const float radius = static_cast<float>(DegToRad(effects.tripod_radius_deg));
  const float pixel_rad = static_cast<float>(kPi / h);
  const float grey = effects.tripod_grey;
  // Three legs in directions fixed by the seed reach the full radius; between them the blob's
  // edge comes in by a fifth of the radius.
  const float leg_phase = static_cast<float>(
      static_cast<double>(Mix64(effects.seed ^ 0x747269706F64ull) >> 11) * 0x1.0p-53 * kTwoPi);
  // A light ring of the logo patch at 70% of the radius.
  const float ring_half_width = std::max(0.035f * radius, 0.75f * pixel_rad);
  const float ring_grey = grey + 0.3f * (1.0f - grey);

  const int first_row = std::max(0, static_cast<int>(std::floor(h * (1.0 - radius / kPi))) - 1);
  ParallelFor(
      first_row, h,
      [&](int64_t y64) {
        const int y = static_cast<int>(y64);
        // Angle from the nadir, and the same as a fraction of the radius.
        const float alpha = static_cast<float>(kPi / 2 + std::asin(rays.sin_lat(y)));
        if (alpha >= radius) return;
        const float r = alpha / radius;
        for (int x = 0; x < w; ++x) {
          float cover = 0.0f, value = grey;
          if (effects.tripod_mode == 1) {
            const float azimuth = static_cast<float>(std::atan2(rays.sin_lon(x), rays.cos_lon(x)));
            const float legs = 0.5f + 0.5f * std::cos(3.0f * (azimuth - leg_phase));
            const float edge = 1.0f - 0.2f * (1.0f - legs * legs * legs * legs);
            // Soft edge over the outer 20% of the (local) radius.
            cover = 1.0f - Smoothstep((r / edge - 0.8f) / 0.2f);
            value = grey * (0.85f + 0.3f * r);
          } else {
            cover = std::clamp((radius - alpha) / pixel_rad, 0.0f, 1.0f);
            const float ring =
                std::max(0.0f, 1.0f - std::abs(alpha - 0.7f * radius) / ring_half_width);
            value = grey + ring * (ring_grey - grey);
          }
          float* p = lin.pixel(x, y);
          for (int c = 0; c < 3; ++c) p[c] += cover * (value - p[c]);
        }
      },
      1);
}

// ---------------------------------------------------------------------------------------------
// JPEG encoder.

ImageF JpegRoundTrip(const ImageF& srgb, int quality) {
  const int w = srgb.width(), h = srgb.height();
  cv::Mat bgr(h, w, CV_8UC3);
  for (int y = 0; y < h; ++y) {
    uint8_t* row = bgr.ptr<uint8_t>(y);
    for (int x = 0; x < w; ++x) {
      const float* p = srgb.pixel(x, y);
      for (int c = 0; c < 3; ++c) {
        row[3 * x + 2 - c] = static_cast<uint8_t>(std::clamp(p[c], 0.0f, 1.0f) * 255.0f + 0.5f);
      }
    }
  }
  cv::Mat decoded;
  try {
    std::vector<uint8_t> bytes;
    if (!cv::imencode(".jpg", bgr, bytes, {cv::IMWRITE_JPEG_QUALITY, quality})) {
      throw Error("camera effects: JPEG encoding of a " + std::to_string(w) + "x" +
                  std::to_string(h) + " image failed");
    }
    decoded = cv::imdecode(bytes, cv::IMREAD_COLOR);
  } catch (const cv::Exception& e) {
    throw Error("camera effects: JPEG round trip failed: " + OneLine(e.what()));
  }
  if (decoded.rows != h || decoded.cols != w || decoded.type() != CV_8UC3) {
    throw Error("camera effects: JPEG decoding of a " + std::to_string(w) + "x" +
                std::to_string(h) + " image failed");
  }
  ImageF out(w, h, 3);
  for (int y = 0; y < h; ++y) {
    const uint8_t* row = decoded.ptr<uint8_t>(y);
    for (int x = 0; x < w; ++x) {
      float* p = out.pixel(x, y);
      for (int c = 0; c < 3; ++c) p[c] = row[3 * x + 2 - c] / 255.0f;
    }
  }
  return out;
}

// ---------------------------------------------------------------------------------------------
// Validation.

std::string Number(double v) {
  char buffer[32];
  std::snprintf(buffer, sizeof(buffer), "%.4g", v);
  return buffer;
}

void Require(bool ok, const char* name, double value, const char* requirement) {
  if (!ok) {
    throw Error(std::string("camera effects: ") + name + " = " + Number(value) + ", must be " +
                requirement);
  }
}

bool InRange(double v, double lo, double hi) { return std::isfinite(v) && v >= lo && v <= hi; }

void Validate(const ImageF& rgb, const CameraEffects& e) {
  if (rgb.channels() != 3 || rgb.height() < 1 || rgb.width() != 2 * rgb.height()) {
    throw Error("camera effects: need a 3-channel equirect image of 2:1 aspect, got " +
                std::to_string(rgb.width()) + "x" + std::to_string(rgb.height()) + "x" +
                std::to_string(rgb.channels()));
  }
  Require(InRange(e.shot_noise, 0, 1), "shot_noise", e.shot_noise, "in [0, 1]");
  Require(InRange(e.read_noise, 0, 1), "read_noise", e.read_noise, "in [0, 1]");
  Require(InRange(e.vignetting, 0, 1), "vignetting", e.vignetting, "in [0, 1]");
  Require(InRange(e.aberration, 0, 0.1), "aberration", e.aberration, "in [0, 0.1]");
  Require(InRange(e.seam_width_deg, 0, 90), "seam_width_deg", e.seam_width_deg, "in [0, 90]");
  Require(InRange(e.seam_blur_px, 0, 100), "seam_blur_px", e.seam_blur_px, "in [0, 100]");
  Require(InRange(e.seam_shift_x_px, -100, 100), "seam_shift_x_px", e.seam_shift_x_px,
          "in [-100, 100]");
  Require(InRange(e.seam_shift_y_px, -100, 100), "seam_shift_y_px", e.seam_shift_y_px,
          "in [-100, 100]");
  Require(InRange(e.seam_gain, 0.5, 2), "seam_gain", e.seam_gain, "in [0.5, 2]");
  Require(e.tripod_mode >= 0 && e.tripod_mode <= 2, "tripod_mode", e.tripod_mode,
          "0 (none), 1 (blob) or 2 (patch)");
  Require(InRange(e.tripod_radius_deg, 0, 90), "tripod_radius_deg", e.tripod_radius_deg,
          "in [0, 90]");
  Require(InRange(e.tripod_grey, 0, 1), "tripod_grey", e.tripod_grey, "in [0, 1]");
  Require(e.jpeg_quality >= 0 && e.jpeg_quality <= 100, "jpeg_quality", e.jpeg_quality,
          "0 (no JPEG) or 1 to 100");
}

}  // namespace

std::string CameraEffects::Describe() const {
  std::string text;
  auto add = [&](const std::string& item) { text += (text.empty() ? "" : " ") + item; };
  if (shot_noise > 0.0f || read_noise > 0.0f) {
    add("noise " + Number(shot_noise) + "/" + Number(read_noise) + " seed " + std::to_string(seed));
  }
  if (vignetting > 0.0f) add("vignette " + Number(vignetting));
  if (aberration > 0.0f) add("aberration " + Number(aberration));
  if (seam_width_deg > 0.0f && seam_blur_px > 0.0f) {
    add("seam " + Number(seam_width_deg) + "deg blur " + Number(seam_blur_px) + "px");
  }
  if (seam_shift_x_px != 0.0f || seam_shift_y_px != 0.0f) {
    add("seam_shift " + Number(seam_shift_x_px) + "," + Number(seam_shift_y_px) + "px");
  }
  if (seam_gain != 1.0f) add("seam_gain " + Number(seam_gain));
  if (tripod_mode != 0 && tripod_radius_deg > 0.0f) {
    add(std::string("tripod ") + (tripod_mode == 1 ? "blob " : "patch ") +
        Number(tripod_radius_deg) + "deg grey " + Number(tripod_grey));
  }
  if (jpeg_quality > 0) add("jpeg " + std::to_string(jpeg_quality));
  return text.empty() ? "none" : text;
}

CameraEffects RandomCameraEffects(Rng& rng) {
  // Every value is drawn whether or not its effect is kept, so each effect's draws are the same
  // whichever others are present.
  CameraEffects e;
  const bool noise = rng.Chance(0.8);
  const float shot = static_cast<float>(rng.Uniform(0.0003, 0.004));
  const float read = static_cast<float>(rng.Uniform(0.0002, 0.003));
  const bool vignette = rng.Chance(0.7);
  const float vignetting = static_cast<float>(rng.Uniform(0.1, 0.5));
  const bool aberration = rng.Chance(0.6);
  const float aberration_amount = static_cast<float>(rng.Uniform(0.001, 0.006));
  const bool seam = rng.Chance(0.6);
  const float seam_width = static_cast<float>(rng.Uniform(2.0, 8.0));
  const float seam_blur = static_cast<float>(rng.Uniform(0.5, 3.0));
  const float shift_x = static_cast<float>(rng.Uniform(-2.0, 2.0));
  const float shift_y = static_cast<float>(rng.Uniform(-2.0, 2.0));
  const float gain = static_cast<float>(rng.Uniform(0.95, 1.05));
  const bool tripod = rng.Chance(0.5);
  const int tripod_mode = rng.Chance(0.5) ? 1 : 2;
  const float tripod_radius = static_cast<float>(rng.Uniform(8.0, 25.0));
  const float tripod_grey = static_cast<float>(rng.Uniform(0.02, 0.15));
  const bool jpeg = rng.Chance(0.7);
  const int quality = rng.UniformInt(55, 95);
  e.seed = rng.Next();

  if (noise) {
    e.shot_noise = shot;
    e.read_noise = read;
  }
  if (vignette) e.vignetting = vignetting;
  if (aberration) e.aberration = aberration_amount;
  if (seam) {
    e.seam_width_deg = seam_width;
    e.seam_blur_px = seam_blur;
    e.seam_shift_x_px = shift_x;
    e.seam_shift_y_px = shift_y;
    e.seam_gain = gain;
  }
  if (tripod) {
    e.tripod_mode = tripod_mode;
    e.tripod_radius_deg = tripod_radius;
    e.tripod_grey = tripod_grey;
  }
  if (jpeg) e.jpeg_quality = quality;
  return e;
}

ImageF ApplyCameraEffects(const ImageF& rgb, const CameraEffects& effects) {
  Validate(rgb, effects);
  const bool optics = effects.aberration > 0.0f || effects.vignetting > 0.0f;
  const bool noise = effects.shot_noise > 0.0f || effects.read_noise > 0.0f;
  const bool seam = (effects.seam_width_deg > 0.0f && effects.seam_blur_px > 0.0f) ||
                    effects.seam_shift_x_px != 0.0f || effects.seam_shift_y_px != 0.0f ||
                    effects.seam_gain != 1.0f;
  const bool tripod = effects.tripod_mode != 0 && effects.tripod_radius_deg > 0.0f;

  ImageF out;
  if (optics || noise || seam || tripod) {
    // Optics, sensor, stitching and tripod, in linear light
    ImageF lin = ToLinearImage(rgb);
    const EquirectRays rays(rgb.width(), rgb.height());
    // A tripod is in the scene: the lenses, the sensor and the stitching see it.
    if (tripod && effects.tripod_mode == 1) ApplyTripod(lin, effects, rays);
    // Work space for the stages that read neighbours (allocated once: big images are slow to get).
    ImageF scratch;
    if (optics || seam) scratch = ImageF(lin.width(), lin.height(), 3);
    if (optics) {
      ApplyOptics(lin, effects, rays, scratch);
      std::swap(lin, scratch);
    }
    if (noise) ApplyNoise(lin, effects);
    if (seam) ApplySeam(lin, scratch, effects, rays);
    // A logo patch is pasted over the stitched image.
    if (tripod && effects.tripod_mode == 2) ApplyTripod(lin, effects, rays);
    ToSrgbInPlace(lin);
    out = std::move(lin);
  } else {
    out = rgb;
  }
  // Encoder
  if (effects.jpeg_quality > 0) out = JpegRoundTrip(out, effects.jpeg_quality);
  return out;
}

}  // namespace eyelevel
