#include "eyelevel/synth/environment.h"

#include <algorithm>
#include <cmath>
#include <system_error>

#include "eyelevel/geometry/sphere.h"
#include "eyelevel/image/io.h"
#include "eyelevel/image/resample.h"
#include "eyelevel/util/error.h"

namespace eyelevel {
namespace {

float Luminance(const Eigen::Vector3f& c) {
  return 0.2126f * c.x() + 0.7152f * c.y() + 0.0722f * c.z();
}

// Index of the first CDF entry above u, minus one: the bin that u falls in.
int FindBin(const float* cdf, int n, float u) {
  const float* it = std::upper_bound(cdf, cdf + n + 1, u);
  return std::clamp(static_cast<int>(it - cdf) - 1, 0, n - 1);
}

}  // namespace

EnvironmentMap::EnvironmentMap(const Eigen::Vector3f& radiance)
    : EnvironmentMap(
          [&] {
            ImageF map(2, 1, 3);
            for (int x = 0; x < 2; ++x) {
              for (int k = 0; k < 3; ++k) map.at(x, 0, k) = radiance[k];
            }
            return map;
          }(),
          1.0f, 0.0, "uniform") {}

EnvironmentMap::EnvironmentMap(const ImageF& linear_rgb, float scale, double yaw_rad,
                               std::string name)
    : name_(std::move(name)), map_(linear_rgb), yaw_rad_(yaw_rad) {
  const int w = map_.width(), h = map_.height();
  if (map_.channels() != 3 || w != 2 * h || h < 1) {
    throw Error("environment map '" + name_ + "' must be 2:1 with 3 channels");
  }
  if (!std::isfinite(scale) || scale < 0.0f) {
    throw Error("environment scale must be finite and >= 0");
  }
  // Scale; replace what is not a finite, non-negative radiance by 0.
  for (float& v : map_.values()) v = std::isfinite(v) && v > 0.0f ? v * scale : 0.0f;

  // Piecewise-constant 2D distribution: weight of a pixel = luminance x solid angle (sin of the
  // polar angle at the row centre); a floor keeps every direction samplable.
  std::vector<double> weight(static_cast<size_t>(w) * h);
  double total = 0.0;
  for (int y = 0; y < h; ++y) {
    const double solid = std::cos(EquirectPixelToLonLat(0, y, w, h).lat);
    for (int x = 0; x < w; ++x) {
      const Eigen::Vector3f c(map_.at(x, y, 0), map_.at(x, y, 1), map_.at(x, y, 2));
      weight[static_cast<size_t>(y) * w + x] = (Luminance(c) + 1e-4) * solid;
      total += weight[static_cast<size_t>(y) * w + x];
    }
  }
  pixel_pdf_.assign(weight.size(), 0.0f);
  row_cdf_.assign(static_cast<size_t>(h) + 1, 0.0f);
  col_cdf_.assign(static_cast<size_t>(h) * (w + 1), 0.0f);
  double row_sum = 0.0;
  for (int y = 0; y < h; ++y) {
    double in_row = 0.0;
    for (int x = 0; x < w; ++x) in_row += weight[static_cast<size_t>(y) * w + x];
    double run = 0.0;
    float* cdf = &col_cdf_[static_cast<size_t>(y) * (w + 1)];
    for (int x = 0; x < w; ++x) {
      const double p = weight[static_cast<size_t>(y) * w + x];
      pixel_pdf_[static_cast<size_t>(y) * w + x] = static_cast<float>(p / total);
      run += p;
      cdf[x + 1] = static_cast<float>(run / in_row);
    }
    cdf[w] = 1.0f;
    row_sum += in_row;
    row_cdf_[static_cast<size_t>(y) + 1] = static_cast<float>(row_sum / total);
  }
  row_cdf_[static_cast<size_t>(h)] = 1.0f;
  row_sin_.resize(static_cast<size_t>(h) + 1);
  row_density_.resize(static_cast<size_t>(h));
  for (int y = 0; y <= h; ++y)
    row_sin_[static_cast<size_t>(y)] = static_cast<float>(std::sin(kPi / 2 - kPi * y / h));
  for (int y = 0; y < h; ++y) {
    const double solid =
        kTwoPi / w * (std::sin(kPi / 2 - kPi * y / h) - std::sin(kPi / 2 - kPi * (y + 1) / h));
    row_density_[static_cast<size_t>(y)] = static_cast<float>(1.0 / solid);
  }
}

ImageF EnvironmentMap::ReadImage(const std::filesystem::path& path, int max_width) {
  ColorImage image;
  try {
    image = ReadColor(path);
  } catch (const Error& e) {
    throw Error("cannot read the HDRI " + path.string() + ": " + e.what());
  }
  ImageF rgb = image.encoding == ColorEncoding::kLinear
                   ? image.rgb
                   : ConvertEncoding(image, ColorEncoding::kLinear).rgb;
  if (rgb.channels() != 3 || rgb.width() != 2 * rgb.height()) {
    throw Error("the HDRI " + path.string() + " is not a 2:1 RGB equirect image");
  }
  if (rgb.width() > max_width) rgb = ResizeEquirect(rgb, max_width, max_width / 2);
  return rgb;
}

EnvironmentMap EnvironmentMap::Load(const std::filesystem::path& path, float scale, double yaw_rad,
                                    int max_width) {
  return EnvironmentMap(ReadImage(path, max_width), scale, yaw_rad, path.stem().string());
}

std::vector<std::filesystem::path> EnvironmentMap::DefaultFiles() {
  std::vector<std::filesystem::path> files;
  const std::filesystem::path folder = "/usr/share/blender/datafiles/studiolights/world";
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator(folder, ec)) {
    if (entry.path().extension() == ".exr") files.push_back(entry.path());
  }
  std::sort(files.begin(), files.end());
  return files;
}

int EnvironmentMap::Pixel(const Eigen::Vector3f& dir, int* x, int* y) const {
  const int w = map_.width(), h = map_.height();
  constexpr float kPiF = static_cast<float>(kPi), kTwoPiF = static_cast<float>(kTwoPi);
  const float norm = dir.norm();
  float lon = std::atan2(dir.x(), -dir.z()) - static_cast<float>(yaw_rad_);
  lon -= kTwoPiF * std::floor((lon + kPiF) / kTwoPiF);
  const float lat = std::asin(std::clamp(dir.y() / std::max(norm, 1e-20f), -1.0f, 1.0f));
  *x = std::clamp(static_cast<int>((lon + kPiF) / kTwoPiF * static_cast<float>(w)), 0, w - 1);
  *y = std::clamp(static_cast<int>((kPiF / 2 - lat) / kPiF * static_cast<float>(h)), 0, h - 1);
  return *y * w + *x;
}

Eigen::Vector3f EnvironmentMap::Radiance(const Eigen::Vector3f& dir) const {
  int x = 0, y = 0;
  const size_t i = 3 * static_cast<size_t>(Pixel(dir, &x, &y));
  const float* v = map_.data();
  return Eigen::Vector3f(v[i], v[i + 1], v[i + 2]);
}

Eigen::Vector3f EnvironmentMap::Sample(float u1, float u2, float* pdf) const {
  const int w = map_.width(), h = map_.height();
  const int y = FindBin(row_cdf_.data(), h, u1);
  const float row_lo = row_cdf_[static_cast<size_t>(y)], row_hi = row_cdf_[y + 1u];
  const float v = row_hi > row_lo ? (u1 - row_lo) / (row_hi - row_lo) : 0.5f;
  const float* cdf = &col_cdf_[static_cast<size_t>(y) * (w + 1)];
  const int x = FindBin(cdf, w, u2);
  const float u = cdf[x + 1] > cdf[x] ? (u2 - cdf[x]) / (cdf[x + 1] - cdf[x]) : 0.5f;
  // Uniform in the pixel's longitude span and in sin(latitude) across its rows (uniform solid
  // angle within the pixel, so the density is constant there), kept off the pixel's borders so
  // that Pdf() finds the same pixel.
  const float lon = (static_cast<float>(x) + std::clamp(u, 1e-3f, 1.0f - 1e-3f)) /
                        static_cast<float>(w) * static_cast<float>(kTwoPi) -
                    static_cast<float>(kPi) + static_cast<float>(yaw_rad_);
  const float s_top = row_sin_[static_cast<size_t>(y)], s_bottom = row_sin_[y + 1u];
  const float s = s_bottom + std::clamp(v, 1e-3f, 1.0f - 1e-3f) * (s_top - s_bottom);
  const float c = std::sqrt(std::max(0.0f, 1.0f - s * s));
  *pdf = pixel_pdf_[static_cast<size_t>(y) * w + x] * row_density_[static_cast<size_t>(y)];
  return Eigen::Vector3f(c * std::sin(lon), s, -c * std::cos(lon));
}

float EnvironmentMap::Pdf(const Eigen::Vector3f& dir) const {
  int x = 0, y = 0;
  const int index = Pixel(dir, &x, &y);
  return pixel_pdf_[static_cast<size_t>(index)] * row_density_[static_cast<size_t>(y)];
}

Eigen::Vector3f EnvironmentMap::Mean() const {
  const int w = map_.width(), h = map_.height();
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (int y = 0; y < h; ++y) {
    const double lat_top = kPi / 2 - kPi * y / h, lat_bottom = kPi / 2 - kPi * (y + 1) / h;
    const double solid = kTwoPi / w * (std::sin(lat_top) - std::sin(lat_bottom));
    for (int x = 0; x < w; ++x) {
      for (int k = 0; k < 3; ++k) sum[k] += map_.at(x, y, k) * solid;
    }
  }
  return (sum / (4.0 * kPi)).cast<float>();
}

}  // namespace eyelevel
