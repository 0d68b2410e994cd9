#include "eyelevel/image/resample.h"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

#include "eyelevel/geometry/sphere.h"
#include "eyelevel/util/threads.h"

namespace eyelevel {
namespace {

// Maps an integer tap (x, y) that may lie outside the image onto the sphere's pixel grid: a row
// above the top (below the bottom) continues over the pole on the column half a turn away.
inline void WrapTap(int& x, int& y, int width, int height) {
  if (y < 0) {
    y = -y - 1;
    x += width / 2;
  } else if (y >= height) {
    y = 2 * height - 1 - y;
    x += width / 2;
  }
  x = WrapColumn(x, width);
}

// Rows are processed in parallel chunks of this many.
constexpr int64_t kRowGrain = 8;

}  // namespace

void SampleEquirectBilinear(const ImageF& image, double x, double y, float* out) {
  const int w = image.width(), h = image.height(), c = image.channels();
  const double fx0 = std::floor(x), fy0 = std::floor(y);
  const float ax = static_cast<float>(x - fx0), ay = static_cast<float>(y - fy0);
  const int x0 = static_cast<int>(fx0), y0 = static_cast<int>(fy0);
  int tx[4] = {x0, x0 + 1, x0, x0 + 1};
  int ty[4] = {y0, y0, y0 + 1, y0 + 1};
  const float weight[4] = {(1 - ax) * (1 - ay), ax * (1 - ay), (1 - ax) * ay, ax * ay};
  for (int k = 0; k < c; ++k) out[k] = 0.0f;
  for (int t = 0; t < 4; ++t) {
    if (weight[t] == 0.0f) continue;
    WrapTap(tx[t], ty[t], w, h);
    const float* p = image.pixel(tx[t], ty[t]);
    for (int k = 0; k < c; ++k) out[k] += weight[t] * p[k];
  }
}

void SampleEquirectNearest(const ImageF& image, double x, double y, float* out) {
  int xi = static_cast<int>(std::lround(x)), yi = static_cast<int>(std::lround(y));
  WrapTap(xi, yi, image.width(), image.height());
  const float* p = image.pixel(xi, yi);
  std::copy(p, p + image.channels(), out);
}

uint8_t SampleEquirectNearest(const ImageU8& image, double x, double y) {
  int xi = static_cast<int>(std::lround(x)), yi = static_cast<int>(std::lround(y));
  WrapTap(xi, yi, image.width(), image.height());
  return image.at(xi, yi);
}

float SampleEquirectDepth(const DepthMap& depth, double x, double y, double max_relative_jump) {
  const double x0 = std::floor(x), y0 = std::floor(y);
  float v[4];
  bool smooth = true;
  float lo = std::numeric_limits<float>::infinity(), hi = 0.0f;
  for (int t = 0; t < 4; ++t) {
    int tx = static_cast<int>(x0) + (t & 1), ty = static_cast<int>(y0) + (t >> 1);
    WrapTap(tx, ty, depth.width(), depth.height());
    v[t] = depth.at(tx, ty);
    if (!std::isfinite(v[t])) {
      smooth = false;
    } else {
      lo = std::min(lo, v[t]);
      hi = std::max(hi, v[t]);
    }
  }
  if (smooth && hi <= lo * (1.0 + max_relative_jump)) {
    const double ax = x - x0, ay = y - y0;
    return static_cast<float>((1 - ax) * (1 - ay) * v[0] + ax * (1 - ay) * v[1] +
                              (1 - ax) * ay * v[2] + ax * ay * v[3]);
  }
  float nearest = 0.0f;
  SampleEquirectNearest(depth, x, y, &nearest);
  return nearest;
}

namespace {

// Fills a cubemap (c3x2 when `face` is nullopt, else one face) of `face_size` pixels per face
// with `channels` values per pixel: sample(x, y, out) writes the value at equirect pixel (x, y)
// of a `width` x `height` panorama.
template <typename T, typename Sample>
Image<T> ToCubemap(int width, int height, int channels, int face_size, std::optional<CubeFace> face,
                   const Sample& sample) {
  EL_CHECK_GT(face_size, 0);
  Image<T> cube(face ? face_size : 3 * face_size, face ? face_size : 2 * face_size, channels);
  ParallelFor(
      0, cube.height(),
      [&](int64_t row) {
        const int y = static_cast<int>(row);
        for (int x = 0; x < cube.width(); ++x) {
          const CubeFace f =
              face ? *face : static_cast<CubeFace>((y / face_size) * 3 + x / face_size);
          const Eigen::Vector3d d =
              CubeFacePixelToDirection(f, x % face_size, y % face_size, face_size);
          const PixelCoord p = DirectionToEquirectPixel(d, width, height);
          sample(p.x, p.y, cube.pixel(x, y));
        }
      },
      kRowGrain);
  return cube;
}

}  // namespace

ImageF EquirectToCubemap(const ImageF& equirect, int face_size, std::optional<CubeFace> face) {
  return ToCubemap<float>(
      equirect.width(), equirect.height(), equirect.channels(), face_size, face,
      [&](double x, double y, float* out) { SampleEquirectBilinear(equirect, x, y, out); });
}

DepthMap EquirectDepthToCubemap(const DepthMap& depth, int face_size, std::optional<CubeFace> face,
                                double max_relative_jump) {
  EL_CHECK_EQ(depth.channels(), 1);
  return ToCubemap<float>(depth.width(), depth.height(), 1, face_size, face,
                          [&](double x, double y, float* out) {
                            *out = SampleEquirectDepth(depth, x, y, max_relative_jump);
                          });
}

ImageU8 EquirectLabelsToCubemap(const ImageU8& labels, int face_size,
                                std::optional<CubeFace> face) {
  EL_CHECK_EQ(labels.channels(), 1);
  return ToCubemap<uint8_t>(
      labels.width(), labels.height(), 1, face_size, face,
      [&](double x, double y, uint8_t* out) { *out = SampleEquirectNearest(labels, x, y); });
}

ImageF CubemapToEquirect(const ImageF& cubemap, int width, int height) {
  EL_CHECK_EQ(cubemap.width() * 2, cubemap.height() * 3);
  const int n = cubemap.height() / 2, c = cubemap.channels();
  ImageF out(width, height, c);
  const EquirectRays rays(width, height);
  // Value of face pixel (u, v), where u or v may be one step outside the face: such taps are
  // taken from the neighbouring face at the same direction.
  auto tap = [&](CubeFace face, int u, int v) -> const float* {
    if (u < 0 || v < 0 || u >= n || v >= n) {
      const CubeFaceCoord other =
          DirectionToCubeFacePixel(CubeFacePixelToDirection(face, u, v, n), n);
      face = other.face;
      u = std::clamp(static_cast<int>(std::lround(other.u)), 0, n - 1);
      v = std::clamp(static_cast<int>(std::lround(other.v)), 0, n - 1);
    }
    return cubemap.pixel(C3x2Column(face) * n + u, C3x2Row(face) * n + v);
  };
  ParallelFor(
      0, height,
      [&](int64_t row) {
        const int y = static_cast<int>(row);
        for (int x = 0; x < width; ++x) {
          const CubeFaceCoord f = DirectionToCubeFacePixel(rays.Direction(x, y), n);
          const double u0 = std::floor(f.u), v0 = std::floor(f.v);
          const float au = static_cast<float>(f.u - u0), av = static_cast<float>(f.v - v0);
          const int ui = static_cast<int>(u0), vi = static_cast<int>(v0);
          const float* p00 = tap(f.face, ui, vi);
          const float* p10 = tap(f.face, ui + 1, vi);
          const float* p01 = tap(f.face, ui, vi + 1);
          const float* p11 = tap(f.face, ui + 1, vi + 1);
          float* o = out.pixel(x, y);
          for (int k = 0; k < c; ++k) {
            o[k] = (1 - au) * (1 - av) * p00[k] + au * (1 - av) * p10[k] + (1 - au) * av * p01[k] +
                   au * av * p11[k];
          }
        }
      },
      kRowGrain);
  return out;
}

ImageF EquirectToPerspective(const ImageF& equirect, const PerspectiveCamera& camera) {
  camera.Check();
  ImageF out(camera.width, camera.height, equirect.channels());
  ParallelFor(
      0, camera.height,
      [&](int64_t row) {
        const int y = static_cast<int>(row);
        for (int x = 0; x < camera.width; ++x) {
          const PixelCoord p = DirectionToEquirectPixel(camera.PixelToDirection(x, y),
                                                        equirect.width(), equirect.height());
          SampleEquirectBilinear(equirect, p.x, p.y, out.pixel(x, y));
        }
      },
      kRowGrain);
  return out;
}

ImageF ResizeEquirect(const ImageF& image, int width, int height) {
  EL_CHECK_GT(width, 0);
  EL_CHECK_GT(height, 0);
  if (width == image.width() && height == image.height()) return image;
  if (width <= image.width() && height <= image.height()) {
    // Area averaging: boxes never straddle the seam, so no wrap is needed.
    cv::Mat src(image.height(), image.width(), CV_32FC(image.channels()),
                const_cast<float*>(image.data()));
    ImageF out(width, height, image.channels());
    cv::Mat dst(height, width, CV_32FC(image.channels()), out.data());
    cv::resize(src, dst, dst.size(), 0, 0, cv::INTER_AREA);
    return out;
  }
  ImageF out(width, height, image.channels());
  const double sx = static_cast<double>(image.width()) / width;
  const double sy = static_cast<double>(image.height()) / height;
  ParallelFor(
      0, height,
      [&](int64_t row) {
        const int y = static_cast<int>(row);
        for (int x = 0; x < width; ++x) {
          SampleEquirectBilinear(image, (x + 0.5) * sx - 0.5, (y + 0.5) * sy - 0.5,
                                 out.pixel(x, y));
        }
      },
      kRowGrain);
  return out;
}

DepthMap ResizeDepth(const DepthMap& depth, int width, int height, double max_relative_jump) {
  EL_CHECK_EQ(depth.channels(), 1);
  if (width == depth.width() && height == depth.height()) return depth;
  DepthMap out(width, height, 1);
  const int sw = depth.width(), sh = depth.height();
  const double sx = static_cast<double>(sw) / width, sy = static_cast<double>(sh) / height;
  ParallelFor(
      0, height,
      [&](int64_t row) {
        const int y = static_cast<int>(row);
        for (int x = 0; x < width; ++x) {
          const double fx = (x + 0.5) * sx - 0.5, fy = (y + 0.5) * sy - 0.5;
          out.at(x, y) = SampleEquirectDepth(depth, fx, fy, max_relative_jump);
        }
      },
      kRowGrain);
  return out;
}

ImageU8 ResizeNearest(const ImageU8& image, int width, int height) {
  ImageU8 out(width, height, image.channels());
  const int c = image.channels();
  for (int y = 0; y < height; ++y) {
    const int sy =
        std::min(image.height() - 1, static_cast<int>((y + 0.5) * image.height() / height));
    for (int x = 0; x < width; ++x) {
      const int sx =
          std::min(image.width() - 1, static_cast<int>((x + 0.5) * image.width() / width));
      std::copy(image.pixel(sx, sy), image.pixel(sx, sy) + c, out.pixel(x, y));
    }
  }
  return out;
}

}  // namespace eyelevel
