#include "eyelevel/render/stereo_render.h"

#include <algorithm>
#include <atomic>
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "eyelevel/geometry/sphere.h"
#include "eyelevel/ldi/cells.h"
#include "eyelevel/render/parallax.h"
#include "eyelevel/util/error.h"
#include "eyelevel/util/fast_math.h"
#include "eyelevel/util/threads.h"
#include "eyelevel/util/timer.h"

namespace eyelevel {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr uint64_t kEmpty = std::numeric_limits<uint64_t>::max();

// A sample's place in one eye's image: pixel coordinates (pixel centres at integers) and the
// distance along the ray; t = +inf for sky, NaN where no ray of this eye reaches the sample.
struct Placed {
  float x = 0.0f;
  float y = 0.0f;
  float t = 0.0f;
};

// Z-buffer entry: the distance's bits (non-negative floats order as their bit patterns) above the
// triangle id, so the atomic minimum keeps the nearest triangle and, on ties, the lower id.
uint64_t PackKey(float t, uint32_t id) {
  return (static_cast<uint64_t>(std::bit_cast<uint32_t>(t)) << 32) | id;
}

struct Barycentric {
  double w0 = 0.0, w1 = 0.0, w2 = 0.0;
};

// Weights of (px, py) in the triangle of the three image points; nullopt-like `inside` false
// outside (with a tolerance, so shared edges are drawn by both neighbours: the z-test decides).
bool Weights(const double* x, const double* y, double px, double py, Barycentric& out) {
  const double area = (x[1] - x[0]) * (y[2] - y[0]) - (x[2] - x[0]) * (y[1] - y[0]);
  if (std::abs(area) < 1e-12) return false;
  const double w0 = ((x[1] - px) * (y[2] - py) - (x[2] - px) * (y[1] - py)) / area;
  const double w1 = ((x[2] - px) * (y[0] - py) - (x[0] - px) * (y[2] - py)) / area;
  const double w2 = 1.0 - w0 - w1;
  constexpr double kEps = -1e-7;
  if (w0 < kEps || w1 < kEps || w2 < kEps) return false;
  out = {w0, w1, w2};
  return true;
}

// Image x of the three corners, unwrapped across the +-180 degree seam so the triangle is
// contiguous (a triangle spanning over half the width crosses it).
void Unwrap(double* x, int width) {
  const double lo = std::min({x[0], x[1], x[2]}), hi = std::max({x[0], x[1], x[2]});
  if (hi - lo <= 0.5 * width) return;
  for (int k = 0; k < 3; ++k) {
    if (x[k] < 0.5 * width) x[k] += width;
  }
}

class EyeRenderer {
 public:
  EyeRenderer(const Ldi& ldi, const StereoRenderOptions& options)
      : ldi_(ldi),
        options_(options),
        w_(ldi.width()),
        h_(ldi.height()),
        placed_(ldi.num_samples()),
        zbuffer_(static_cast<size_t>(ldi.width()) * ldi.height()) {
    // Rows whose centre lies within merge_end_deg of the equator get the ODS render; the rest
    // are the mono render's.
    const double limit = DegToRad(options.merge_end_deg);
    row_begin_ = h_;
    row_end_ = 0;
    for (int y = 0; y < h_; ++y) {
      if (std::abs(EquirectPixelToLonLat(0, y, w_, h_).lat) < limit) {
        row_begin_ = std::min(row_begin_, y);
        row_end_ = y + 1;
      }
    }
    sin_lon_.resize(w_);
    cos_lon_.resize(w_);
    for (int x = 0; x < w_; ++x) {
      const double lon = EquirectPixelToLonLat(x, 0, w_, h_).lon;
      sin_lon_[x] = std::sin(lon);
      cos_lon_[x] = std::cos(lon);
    }
    sin_lat_.resize(h_);
    cos_lat_.resize(h_);
    for (int y = 0; y < h_; ++y) {
      const double lat = EquirectPixelToLonLat(0, y, w_, h_).lat;
      sin_lat_[y] = std::sin(lat);
      cos_lat_[y] = std::cos(lat);
    }
  }

  void Render(Eye eye, const LdiRenderResult& mono, ImageF& color, DepthMap& depth,
              ImageU8& holes) {
    Place(eye);
    Rasterize();
    color = ImageF(w_, h_, 3);
    depth = DepthMap(w_, h_, 1, kInf);
    holes = ImageU8(w_, h_, 1);
    Resolve(mono, color, depth, holes);
  }

 private:
  void Place(Eye eye) {
    ScopedTimer timer("stereo render: project");
    const double dy = options_.shift_m;
    const double px_per_rad_x = w_ / (2.0 * kPi), px_per_rad_y = h_ / kPi;
    ParallelFor(
        0, static_cast<int64_t>(ldi_.num_samples()),
        [&](int64_t i) {
          const LdiSample& s = ldi_.sample(static_cast<int32_t>(i));
          Placed& p = placed_[static_cast<size_t>(i)];
          if (!std::isfinite(s.depth_m)) {
            p = {static_cast<float>(s.x), static_cast<float>(s.y), kInf};
            return;
          }
          const double r = s.depth_m;
          const Eigen::Vector3d point(r * cos_lat_[s.y] * sin_lon_[s.x], r * sin_lat_[s.y] - dy,
                                      -r * cos_lat_[s.y] * cos_lon_[s.x]);
          const OdsProjection o = ProjectOds(point, eye, options_);
          if (!o.valid) {
            p = {0.0f, 0.0f, std::numeric_limits<float>::quiet_NaN()};
            return;
          }
          p.x = static_cast<float>((o.lon + kPi) * px_per_rad_x - 0.5);
          p.y = static_cast<float>((0.5 * kPi - o.lat) * px_per_rad_y - 0.5);
          p.t = static_cast<float>(o.distance);
        },
        4096);
  }

  // The three corners' image points of triangle `id`, unwrapped; false when a corner has no
  // place in this eye or the triangle mixes sky and surface.
  bool Corners(uint32_t id, std::array<int32_t, 3>& tri, double* x, double* y, float* t) const {
    const auto corners = CellTriangle(ldi_, static_cast<int32_t>(id / kCellTriangleKinds),
                                      static_cast<int>(id % kCellTriangleKinds));
    if (!corners) return false;
    tri = *corners;
    int sky = 0;
    for (int k = 0; k < 3; ++k) {
      const Placed& p = placed_[static_cast<size_t>(tri[k])];
      if (std::isnan(p.t)) return false;
      x[k] = p.x;
      y[k] = p.y;
      t[k] = p.t;
      sky += std::isinf(p.t) ? 1 : 0;
    }
    if (sky != 0 && sky != 3) return false;
    Unwrap(x, w_);
    return true;
  }

  void Rasterize() {
    ScopedTimer timer("stereo render: rasterize");
    std::fill(zbuffer_.begin(), zbuffer_.end(), kEmpty);
    const int64_t n = static_cast<int64_t>(ldi_.num_samples());
    ParallelFor(
        0, n,
        [&](int64_t key) {
          for (int kind = 0; kind < kCellTriangleKinds; ++kind) {
            const uint32_t id = static_cast<uint32_t>(key * kCellTriangleKinds + kind);
            std::array<int32_t, 3> tri;
            double x[3], y[3];
            float t[3];
            if (!Corners(id, tri, x, y, t)) continue;
            const double x_lo = std::min({x[0], x[1], x[2]}), x_hi = std::max({x[0], x[1], x[2]});
            // Longer than a quarter turn: a sliver through a pole region, never a surface cell.
            if (x_hi - x_lo > 0.25 * w_) continue;
            const int y0 =
                std::max(row_begin_, static_cast<int>(std::ceil(std::min({y[0], y[1], y[2]}))));
            const int y1 =
                std::min(row_end_ - 1, static_cast<int>(std::floor(std::max({y[0], y[1], y[2]}))));
            const int x0 = static_cast<int>(std::ceil(x_lo)),
                      x1 = static_cast<int>(std::floor(x_hi));
            const bool sky = std::isinf(t[0]);
            for (int py = y0; py <= y1; ++py) {
              for (int px = x0; px <= x1; ++px) {
                Barycentric b;
                if (!Weights(x, y, px, py, b)) continue;
                const float depth =
                    sky ? kInf : static_cast<float>(b.w0 * t[0] + b.w1 * t[1] + b.w2 * t[2]);
                Write(static_cast<size_t>(py) * w_ + WrapColumn(px, w_), depth, id);
              }
            }
          }
        },
        1024);
  }

  void Write(size_t index, float depth, uint32_t id) {
    const uint64_t key = PackKey(depth, id);
    std::atomic_ref<uint64_t> cell(zbuffer_[index]);
    uint64_t current = cell.load(std::memory_order_relaxed);
    while (key < current && !cell.compare_exchange_weak(current, key, std::memory_order_relaxed)) {
    }
  }

  void Resolve(const LdiRenderResult& mono, ImageF& color, DepthMap& depth, ImageU8& holes) {
    ScopedTimer timer("stereo render: resolve");
    ParallelFor(0, h_, [&](int64_t row) {
      const int y = static_cast<int>(row);
      for (int x = 0; x < w_; ++x) {
        float* rgb = color.pixel(x, y);
        if (y < row_begin_ || y >= row_end_) {
          const float* m = mono.color.pixel(x, y);
          rgb[0] = m[0], rgb[1] = m[1], rgb[2] = m[2];
          depth.at(x, y) = mono.depth.at(x, y);
          holes.at(x, y) = mono.hole_mask.at(x, y);
          continue;
        }
        const uint64_t key = zbuffer_[static_cast<size_t>(y) * w_ + x];
        std::array<int32_t, 3> tri;
        double cx[3], cy[3];
        float t[3];
        if (key == kEmpty || !Corners(static_cast<uint32_t>(key & 0xffffffffu), tri, cx, cy, t)) {
          holes.at(x, y) = 1;
          continue;
        }
        // The pixel in the triangle's unwrapped frame.
        double px = x;
        if (std::min({cx[0], cx[1], cx[2]}) > x + 0.5 * w_) px += w_;
        Barycentric b;
        if (!Weights(cx, cy, px, y, b)) b = {1.0 / 3, 1.0 / 3, 1.0 / 3};
        const std::array<float, 3>* c[3] = {&ldi_.sample(tri[0]).rgb, &ldi_.sample(tri[1]).rgb,
                                            &ldi_.sample(tri[2]).rgb};
        for (int k = 0; k < 3; ++k) {
          rgb[k] = static_cast<float>(b.w0 * (*c[0])[k] + b.w1 * (*c[1])[k] + b.w2 * (*c[2])[k]);
        }
        depth.at(x, y) = std::bit_cast<float>(static_cast<uint32_t>(key >> 32));
      }
    });
  }

  const Ldi& ldi_;
  const StereoRenderOptions& options_;
  int w_, h_;
  int row_begin_ = 0, row_end_ = 0;
  std::vector<double> sin_lon_, cos_lon_, sin_lat_, cos_lat_;
  std::vector<Placed> placed_;
  std::vector<uint64_t> zbuffer_;
};

}  // namespace

void StereoRenderOptions::Check() const {
  if (!std::isfinite(shift_m)) throw Error("shift must be a finite number of metres");
  if (!(ipd_m >= 0.0 && ipd_m <= 1.0)) {
    throw Error("interpupillary distance must be between 0 and 1000 mm");
  }
  if (!(merge_start_deg >= 0.0 && merge_start_deg < merge_end_deg && merge_end_deg <= 90.0)) {
    throw Error("pole merging needs 0 <= start < end <= 90 degrees of latitude");
  }
  if (!(fringe_alpha >= 0.0 && fringe_alpha <= 1.0)) {
    throw Error("fringe opacity must be in [0, 1]");
  }
}

double OdsEyeRadius(const StereoRenderOptions& options, double lat_rad) {
  const double lat = RadToDeg(std::abs(lat_rad));
  const double u = std::clamp(
      (lat - options.merge_start_deg) / (options.merge_end_deg - options.merge_start_deg), 0.0,
      1.0);
  return 0.5 * options.ipd_m * (1.0 - u * u * (3.0 - 2.0 * u));
}

OdsProjection ProjectOds(const Eigen::Vector3d& p, Eye eye, const StereoRenderOptions& options) {
  OdsProjection out;
  const double rho = std::hypot(p.x(), p.z());
  // The latitude depends on the radius, which depends on the latitude: with the full radius
  // where that lands below the merge (most points), else a fixed point, reached in a few steps
  // because the radius changes slowly (r / rho << 1 wherever it is not zero).
  const double full = 0.5 * options.ipd_m;
  double r = full;
  double lat = rho > full ? std::atan2(p.y(), std::sqrt(rho * rho - full * full)) : 0.0;
  if (!(rho > full) || std::abs(lat) > DegToRad(options.merge_start_deg)) {
    lat = std::atan2(p.y(), rho);
    for (int i = 0; i < 4; ++i) {
      r = OdsEyeRadius(options, lat);
      if (rho <= r) return out;
      lat = std::atan2(p.y(), std::sqrt(rho * rho - r * r));
    }
    r = OdsEyeRadius(options, lat);
    if (rho <= r) return out;
  }
  const double sign = eye == Eye::kRight ? 1.0 : -1.0;
  double lon = std::atan2(p.x(), -p.z()) - std::asin(sign * r / rho);
  if (lon <= -kPi) lon += 2.0 * kPi;
  if (lon > kPi) lon -= 2.0 * kPi;
  out.lon = lon;
  out.lat = lat;
  out.distance = std::sqrt(std::max(0.0, rho * rho - r * r + p.y() * p.y()));
  out.valid = true;
  return out;
}

StereoRenderResult RenderLdiStereo(const Ldi& ldi, const StereoRenderOptions& options) {
  options.Check();
  EL_CHECK_GE(ldi.num_samples(), static_cast<size_t>(ldi.width()) * ldi.height());
  if (ldi.num_samples() > std::numeric_limits<uint32_t>::max() / kCellTriangleKinds) {
    throw Error("the LDI has too many samples for the stereo renderer (" +
                std::to_string(ldi.num_samples()) + ")");
  }
  StereoRenderResult result;
  LdiRenderOptions mono;
  mono.shift_m = options.shift_m;
  mono.fringe_alpha = options.fringe_alpha;
  mono.fill_holes = options.fill_holes;
  RenderLdi(ldi, mono, result.mono);
  EyeRenderer renderer(ldi, options);
  for (const Eye eye : {Eye::kLeft, Eye::kRight}) {
    const int e = static_cast<int>(eye);
    renderer.Render(eye, result.mono, result.color[e], result.depth[e], result.hole_mask[e]);
    if (options.fill_holes) {
      ScopedTimer timer("stereo render: fill holes");
      FillHolesByInterpolation(result.hole_mask[e], result.color[e], &result.depth[e]);
    }
  }
  return result;
}

StereoLayout ParseStereoLayout(const std::string& name) {
  if (name == "top-bottom") return StereoLayout::kTopBottom;
  if (name == "side-by-side") return StereoLayout::kSideBySide;
  if (name == "vr-photo") return StereoLayout::kVrPhoto;
  throw Error("unknown stereo layout '" + name + "' (valid: top-bottom, side-by-side, vr-photo)");
}

const char* StereoLayoutName(StereoLayout layout) {
  switch (layout) {
    case StereoLayout::kTopBottom:
      return "top-bottom";
    case StereoLayout::kSideBySide:
      return "side-by-side";
    case StereoLayout::kVrPhoto:
      return "vr-photo";
  }
  return "?";
}

template <typename T>
Image<T> PackStereo(const Image<T>& left, const Image<T>& right, StereoLayout layout) {
  EL_CHECK(left.SameShape(right));
  const int w = left.width(), h = left.height(), c = left.channels();
  const bool tb = layout != StereoLayout::kSideBySide;
  Image<T> packed(tb ? w : 2 * w, tb ? 2 * h : h, c);
  for (int y = 0; y < h; ++y) {
    std::copy_n(left.pixel(0, y), static_cast<size_t>(w) * c, packed.pixel(0, y));
    std::copy_n(right.pixel(0, y), static_cast<size_t>(w) * c,
                tb ? packed.pixel(0, h + y) : packed.pixel(w, y));
  }
  return packed;
}

template ImageF PackStereo(const ImageF&, const ImageF&, StereoLayout);
template ImageU8 PackStereo(const ImageU8&, const ImageU8&, StereoLayout);

}  // namespace eyelevel
