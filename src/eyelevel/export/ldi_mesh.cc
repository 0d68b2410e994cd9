#include "eyelevel/export/ldi_mesh.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <string>

#include <Eigen/Core>

#include "eyelevel/geometry/sphere.h"
#include "eyelevel/image/io.h"
#include "eyelevel/ldi/cells.h"
#include "eyelevel/util/error.h"

namespace eyelevel {
namespace {

using Vec3 = Eigen::Vector3d;

constexpr uint8_t kFloorClass = 1;         // DESIGN.md semantic class of the floor.
constexpr double kFloorToleranceM = 1e-3;  // Heights this close below y = 0 count as on it.

// Samples as mesh corners: indices into the LDI, or apex vertices of the pole caps (indices
// >= the LDI's sample count, into `apexes`).
struct Apex {
  Vec3 position;
  double u = 0.0, v = 0.0;
  int layer = 0;
};

struct Triangle {
  std::array<int64_t, 3> corner{};
};

class MeshBuilder {
 public:
  MeshBuilder(const Ldi& ldi, const LdiMeshOptions& options)
      : ldi_(ldi),
        options_(options),
        w_(ldi.width()),
        h_(ldi.height()),
        n_(static_cast<int64_t>(ldi.num_samples())),
        eye_(0.0, options.capture_height_m, 0.0) {
    positions_.resize(static_cast<size_t>(n_));
    radii_.resize(static_cast<size_t>(n_));
    for (int64_t i = 0; i < n_; ++i) {
      const LdiSample& s = ldi_.sample(static_cast<int32_t>(i));
      const Vec3 dir = EquirectPixelToDirection(s.x, s.y, w_, h_);
      const double r = std::isfinite(s.depth_m) ? s.depth_m : options_.sky_radius_m;
      radii_[static_cast<size_t>(i)] = r;
      positions_[static_cast<size_t>(i)] = eye_ + r * dir;
    }
    LiftHiddenFloor();
    triangles_.resize(static_cast<size_t>(ldi.num_layers()));
  }

  LdiMesh Build() {
    std::vector<uint8_t> in_block(static_cast<size_t>(w_) * h_, 0);
    if (options_.simplify_tolerance_deg > 0.0) {
      const int k = LargestBlock();
      if (k >= 4) {
        for (int y0 = 0; y0 + k <= h_ - 1; y0 += k) {
          for (int x0 = 0; x0 + k <= w_; x0 += k) TryBlock(x0, y0, k, in_block);
        }
      }
    }
    EmitCells(in_block);
    EmitPoleCaps();
    LdiMesh mesh;
    mesh.full_resolution_triangles = full_resolution_triangles_;
    mesh.lifted_floor_samples = lifted_floor_samples_;
    mesh.layers.resize(triangles_.size());
    std::vector<int32_t> vertex_of(static_cast<size_t>(2 * n_), -1);
    for (size_t k = 0; k < triangles_.size(); ++k) {
      mesh.layers[k] = MakeLayer(static_cast<int>(k), vertex_of, mesh.texel_conflicts);
    }
    return mesh;
  }

 private:
  const LdiSample& S(int32_t i) const { return ldi_.sample(i); }
  int32_t Link(int32_t i, LinkDir dir) const { return S(i).link[static_cast<int>(dir)]; }
  int32_t Pixel(int x, int y) const { return static_cast<int32_t>(y * w_ + (x % w_)); }

  // When the capture shows a floor (a layer-0 sample labelled floor), lifts the inpainted samples
  // (finite depth, on a downward ray) that lie below the floor plane y = 0 onto it, or onto the
  // height of the captured surface their hidden region continues where that is lower (a real
  // drop: stairs down, a bank, water): the lowest layer-0 sample linked to the region (a
  // connected set of finite inpainted samples). The LDI builder inpaints depth without planes and
  // keeps hidden samples a disparity jump behind their foreground, which continued the wall
  // behind furniture below the floor line and put the hidden floor behind objects standing on it
  // up to (jump - 1) x the capture height below the floor (17 cm at 1.5 m). A lifted sample moves
  // along its ray onto the floor behind its foreground, never in front of the captured sample of
  // its pixel. Without a floor label (an unbounded wall, an unlabelled LDI) nothing is moved.
  void LiftHiddenFloor() {
    const int64_t captured = static_cast<int64_t>(w_) * h_;  // Layer 0 is [0, W H).
    bool has_floor = false;
    for (int32_t i = 0; i < static_cast<int32_t>(captured) && !has_floor; ++i) {
      has_floor = S(i).label == kFloorClass && std::isfinite(S(i).depth_m);
    }
    if (!has_floor) return;
    auto hidden = [&](int32_t i) { return i >= captured && std::isfinite(S(i).depth_m); };
    std::vector<double> lowest(static_cast<size_t>(n_), 0.0);  // Lowest height allowed.
    std::vector<uint8_t> seen(static_cast<size_t>(n_), 0);
    std::vector<int32_t> region, stack;
    for (int32_t start = static_cast<int32_t>(captured); start < static_cast<int32_t>(n_);
         ++start) {
      if (seen[static_cast<size_t>(start)] || !hidden(start)) continue;
      // The region of `start`, and the lowest captured sample it links to.
      region.clear();
      stack.assign(1, start);
      seen[static_cast<size_t>(start)] = 1;
      double low = 0.0;
      while (!stack.empty()) {
        const int32_t u = stack.back();
        stack.pop_back();
        region.push_back(u);
        for (int32_t v : S(u).link) {
          if (v < 0) continue;
          if (v < captured) {
            if (std::isfinite(S(v).depth_m)) {
              low = std::min(low, positions_[static_cast<size_t>(v)].y());
            }
          } else if (hidden(v) && !seen[static_cast<size_t>(v)]) {
            seen[static_cast<size_t>(v)] = 1;
            stack.push_back(v);
          }
        }
      }
      for (int32_t u : region) lowest[static_cast<size_t>(u)] = low;
    }
    for (int64_t i = captured; i < n_; ++i) {
      const LdiSample& s = S(static_cast<int32_t>(i));
      if (!std::isfinite(s.depth_m)) continue;
      const Vec3 dir = EquirectPixelToDirection(s.x, s.y, w_, h_);
      const double low = lowest[static_cast<size_t>(i)];
      if (dir.y() >= 0.0 || positions_[static_cast<size_t>(i)].y() >= low) continue;
      double r = (eye_.y() - low) / -dir.y();
      const float front = S(Pixel(s.x, s.y)).depth_m;
      if (std::isfinite(front)) r = std::max(r, static_cast<double>(front));
      if (r >= radii_[static_cast<size_t>(i)]) continue;
      radii_[static_cast<size_t>(i)] = r;
      positions_[static_cast<size_t>(i)] = eye_ + r * dir;
      ++lifted_floor_samples_;
    }
  }

  // The largest power-of-two block within max_block_deg, or 0 below 4 pixels. Blocks also leave
  // room for the seam rule of MakeLayer (a triangle spanning over half the width crosses it).
  int LargestBlock() const {
    const double max_px = std::min(options_.max_block_deg / 360.0 * w_, w_ / 4.0);
    if (max_px < 4.0) return 0;
    int k = 4;
    while (2 * k <= max_px) k *= 2;
    return k;
  }

  // Right and down neighbours of a sample within the pixel quad (no pole crossing).
  int32_t Right(int32_t i) const { return Link(i, kLinkRight); }
  int32_t Down(int32_t i) const { return S(i).y + 1 < h_ ? Link(i, kLinkDown) : -1; }

  // Layer-0 cell (x, y) with all four links between its captured samples.
  bool FullLayer0Cell(int x, int y) const {
    const int32_t a = Pixel(x, y), b = Pixel(x + 1, y), c = Pixel(x, y + 1),
                  d = Pixel(x + 1, y + 1);
    return Right(a) == b && Down(a) == c && Down(b) == d && Right(c) == d;
  }

  // Corner (sample) of a block's border polygon, walked counter-clockwise as seen from the eye:
  // down the left side, right along the bottom, up the right side, left along the top.
  std::array<int, 2> BorderPoint(int x0, int y0, int k, int i) const {
    if (i < k) return {x0, y0 + i};
    if (i < 2 * k) return {x0 + (i - k), y0 + k};
    if (i < 3 * k) return {x0 + k, y0 + k - (i - 2 * k)};
    return {x0 + k - (i - 3 * k), y0};
  }

  // The fan triangle of a block holding pixel point (px, py): border index i of its first
  // border corner and the barycentric weights of (centre, border i, border i + 1).
  struct FanHit {
    int i = 0;
    double wm = 0, w0 = 0, w1 = 0;
  };
  FanHit LocateInFan(int x0, int y0, int k, double px, double py) const {
    const double mx = x0 + 0.5 * k, my = y0 + 0.5 * k;
    for (int i = 0; i < 4 * k; ++i) {
      const auto p0 = BorderPoint(x0, y0, k, i), p1 = BorderPoint(x0, y0, k, (i + 1) % (4 * k));
      const double ax = p0[0] - mx, ay = p0[1] - my, bx = p1[0] - mx, by = p1[1] - my;
      const double qx = px - mx, qy = py - my;
      const double det = ax * by - ay * bx;
      const double w0 = (qx * by - qy * bx) / det, w1 = (ax * qy - ay * qx) / det;
      constexpr double kEps = -1e-9;
      if (w0 >= kEps && w1 >= kEps && w0 + w1 <= 1.0 - kEps) return {i, 1.0 - w0 - w1, w0, w1};
    }
    return {0, 1.0, 0.0, 0.0};  // The centre itself.
  }

  // Accepts the k x k block at (x0, y0) as one fan when all its cells are fully linked layer-0
  // quads and every interior sample lies within the tolerance of the fan; else tries its four
  // quarters. Blocks below 4 pixels are left to the per-cell triangulation.
  void TryBlock(int x0, int y0, int k, std::vector<uint8_t>& in_block) {
    if (k < 4) return;
    bool full = true;
    for (int y = y0; y < y0 + k && full; ++y) {
      for (int x = x0; x < x0 + k && full; ++x) full = FullLayer0Cell(x, y);
    }
    if (full && FanFits(x0, y0, k)) {
      for (int y = y0; y < y0 + k; ++y) {
        for (int x = x0; x < x0 + k; ++x) in_block[static_cast<size_t>(y) * w_ + x] = 1;
      }
      const int64_t centre = Pixel(x0 + k / 2, y0 + k / 2);
      for (int i = 0; i < 4 * k; ++i) {
        const auto p0 = BorderPoint(x0, y0, k, i), p1 = BorderPoint(x0, y0, k, (i + 1) % (4 * k));
        triangles_[0].push_back({{centre, Pixel(p0[0], p0[1]), Pixel(p1[0], p1[1])}});
      }
      full_resolution_triangles_ += 2LL * k * k;
      return;
    }
    const int half = k / 2;
    if (half < 4) return;
    TryBlock(x0, y0, half, in_block);
    TryBlock(x0 + half, y0, half, in_block);
    TryBlock(x0, y0 + half, half, in_block);
    TryBlock(x0 + half, y0 + half, half, in_block);
  }

  // Whether the fan of a block stays within the tolerance at every interior sample: the angle
  // between where the fan puts the sample's texel and where the sample is, seen from the capture
  // eye (the tangential error over the distance) or from an eye moved by up to max_eye_offset_m
  // (which also turns radial errors into angular ones, in proportion to offset / distance).
  bool FanFits(int x0, int y0, int k) const {
    const double tolerance_rad = options_.simplify_tolerance_deg * kPi / 180.0;
    const Vec3& centre = positions_[static_cast<size_t>(Pixel(x0 + k / 2, y0 + k / 2))];
    for (int y = y0 + 1; y < y0 + k; ++y) {
      for (int x = x0 + 1; x < x0 + k; ++x) {
        if (x == x0 + k / 2 && y == y0 + k / 2) continue;
        const FanHit hit = LocateInFan(x0, y0, k, x, y);
        const auto p0 = BorderPoint(x0, y0, k, hit.i);
        const auto p1 = BorderPoint(x0, y0, k, (hit.i + 1) % (4 * k));
        const Vec3 fan = hit.wm * centre + hit.w0 * positions_[Pixel(p0[0], p0[1])] +
                         hit.w1 * positions_[Pixel(p1[0], p1[1])];
        const Vec3& actual = positions_[static_cast<size_t>(Pixel(x, y))];
        const Vec3 ray = actual - eye_;
        const double r = ray.norm();
        const Vec3 error = fan - actual;
        const double radial = error.dot(ray) / r;
        const double tangential = (error - radial * ray / r).norm();
        const double angle = (tangential + std::abs(radial) * options_.max_eye_offset_m / r) / r;
        if (angle > tolerance_rad) return false;
      }
    }
    return true;
  }

  int Layer(int64_t corner) const {
    return corner < n_ ? S(static_cast<int32_t>(corner)).layer
                       : apexes_[static_cast<size_t>(corner - n_)].layer;
  }

  void Emit(int64_t a, int64_t b, int64_t c) {
    const int layer = std::max({Layer(a), Layer(b), Layer(c)});
    triangles_[static_cast<size_t>(layer)].push_back({{a, b, c}});
    ++full_resolution_triangles_;
  }

  // The linked pixel quads of every layer (ldi/cells.h): triangles a-c-d and a-d-b where their
  // two links exist; where neither does, a-c-b or c-d-b when their two links do. So a triangle
  // never spans a cut link, and no quad gets two overlapping triangles.
  void EmitCells(const std::vector<uint8_t>& in_block) {
    for (int32_t a = 0; a < static_cast<int32_t>(n_); ++a) {
      const LdiSample& s = S(a);
      if (s.layer == 0 && in_block[static_cast<size_t>(s.y) * w_ + s.x]) continue;
      for (int kind = 0; kind < 3; ++kind) {
        if (const auto t = CellTriangle(ldi_, a, kind)) Emit((*t)[0], (*t)[1], (*t)[2]);
      }
    }
    // The lower-right triangles of quads whose upper-left corner is cut from both neighbours.
    for (int32_t d = 0; d < static_cast<int32_t>(n_); ++d) {
      if (const auto t = CellTriangle(ldi_, d, 3)) Emit((*t)[0], (*t)[1], (*t)[2]);
    }
    // Layer-0 cells inside accepted blocks were counted by TryBlock.
  }

  // Closes the poles: between two right-linked samples of the top (bottom) row, a triangle to
  // an apex on the pole axis at their mean depth (the sky radius for sky). A bottom apex whose
  // samples are not below the floor is not either (the mean depth of a floor under the nadir
  // would put it a hair below).
  void EmitPoleCaps() {
    for (int32_t a = 0; a < static_cast<int32_t>(n_); ++a) {
      const LdiSample& s = S(a);
      if (s.y != 0 && s.y != h_ - 1) continue;
      const int32_t b = Right(a);
      if (b < 0) continue;
      const bool top = s.y == 0;
      const double ra = radii_[static_cast<size_t>(a)], rb = radii_[static_cast<size_t>(b)];
      Apex apex;
      apex.position = eye_ + Vec3(0.0, top ? 1.0 : -1.0, 0.0) * (0.5 * (ra + rb));
      const double sample_low =
          std::min(positions_[static_cast<size_t>(a)].y(), positions_[static_cast<size_t>(b)].y());
      if (!top && sample_low >= -kFloorToleranceM) {
        apex.position.y() = std::max(apex.position.y(), std::min(0.0, sample_low));
      }
      apex.u = (s.x + 1.0) / w_;  // Midway between the two pixel centres.
      apex.v = top ? 0.0 : 1.0;
      apex.layer = std::max(s.layer, S(b).layer);
      apexes_.push_back(apex);
      const int64_t apex_corner = n_ + static_cast<int64_t>(apexes_.size()) - 1;
      if (top) {
        Emit(a, b, apex_corner);
      } else {
        Emit(a, apex_corner, b);
      }
    }
  }

  LayerMesh MakeLayer(int layer, std::vector<int32_t>& vertex_of, int64_t& conflicts) const {
    LayerMesh mesh;
    const std::vector<Triangle>& tris = triangles_[static_cast<size_t>(layer)];
    mesh.indices.reserve(tris.size() * 3);
    std::vector<int64_t> used_keys;
    auto add_vertex = [&](const Vec3& p, double u, double v) {
      mesh.positions.insert(
          mesh.positions.end(),
          {static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(p.z())});
      mesh.uvs.insert(mesh.uvs.end(), {static_cast<float>(u), static_cast<float>(v)});
      return static_cast<uint32_t>(mesh.positions.size() / 3 - 1);
    };
    for (const Triangle& t : tris) {
      // A triangle spanning more than half the width crosses the seam: its left-side corners
      // continue past u = 1.
      int min_x = w_, max_x = -1;
      for (int64_t c : t.corner) {
        if (c < n_) {
          min_x = std::min(min_x, S(static_cast<int32_t>(c)).x);
          max_x = std::max(max_x, S(static_cast<int32_t>(c)).x);
        }
      }
      const bool crosses_seam = max_x - min_x > w_ / 2;
      for (int64_t c : t.corner) {
        if (c >= n_) {
          const Apex& apex = apexes_[static_cast<size_t>(c - n_)];
          const bool wrap = crosses_seam && apex.u < 0.5;
          mesh.indices.push_back(add_vertex(apex.position, apex.u + (wrap ? 1.0 : 0.0), apex.v));
          continue;
        }
        const LdiSample& s = S(static_cast<int32_t>(c));
        const bool wrap = crosses_seam && s.x < w_ / 2;
        const int64_t key = 2 * c + (wrap ? 1 : 0);
        int32_t& v = vertex_of[static_cast<size_t>(key)];
        if (v < 0) {
          v = static_cast<int32_t>(add_vertex(positions_[static_cast<size_t>(c)],
                                              (s.x + 0.5) / w_ + (wrap ? 1.0 : 0.0),
                                              (s.y + 0.5) / h_));
          used_keys.push_back(key);
        }
        mesh.indices.push_back(static_cast<uint32_t>(v));
      }
    }
    mesh.texture = MakeTexture(layer, used_keys, conflicts);
    for (int64_t key : used_keys) vertex_of[static_cast<size_t>(key)] = -1;
    return mesh;
  }

  // The layer's texture: all its own samples' colours, then those of the other layers' samples
  // its triangles use, then one ring of dilation so bilinear filtering at triangle borders does not
  // pull in empty texels, then the rest filled by pull-push so coarser mipmap levels do not either;
  // finally capped to options_.texture.max_size.
  ImageU8 MakeTexture(int layer, const std::vector<int64_t>& used_keys, int64_t& conflicts) const {
    ImageU8 texture(w_, h_, 3);
    std::vector<int32_t> owner(static_cast<size_t>(w_) * h_, -1);
    const bool linear = ldi_.encoding() == ColorEncoding::kLinear;
    auto put = [&](int32_t i) {
      const LdiSample& s = S(i);
      int32_t& o = owner[static_cast<size_t>(s.y) * w_ + s.x];
      if (o == i) return;
      if (o >= 0) {
        ++conflicts;
        return;
      }
      o = i;
      uint8_t* px = texture.pixel(s.x, s.y);
      for (int ch = 0; ch < 3; ++ch) {
        const float value = linear ? LinearToSrgb(s.rgb[ch]) : s.rgb[ch];
        px[ch] = static_cast<uint8_t>(std::lround(std::clamp(value, 0.0f, 1.0f) * 255.0f));
      }
    };
    // Every sample of the layer, vertex or not: merged blocks sample their interior texels.
    for (int32_t i = 0; i < static_cast<int32_t>(n_); ++i) {
      if (S(i).layer == layer) put(i);
    }
    for (int64_t key : used_keys) {
      const int32_t i = static_cast<int32_t>(key / 2);
      if (S(i).layer != layer) put(i);
    }
    // One ring of dilation (mean of the filled 8-neighbours), wrapping in x.
    ImageU8 dilated = texture;
    ImageU8 known(w_, h_, 1);
    for (int y = 0; y < h_; ++y) {
      for (int x = 0; x < w_; ++x) known.at(x, y) = owner[static_cast<size_t>(y) * w_ + x] >= 0;
    }
    for (int y = 0; y < h_; ++y) {
      for (int x = 0; x < w_; ++x) {
        if (owner[static_cast<size_t>(y) * w_ + x] >= 0) continue;
        int sum[3] = {0, 0, 0}, count = 0;
        for (int dy = -1; dy <= 1; ++dy) {
          const int yy = y + dy;
          if (yy < 0 || yy >= h_) continue;
          for (int dx = -1; dx <= 1; ++dx) {
            const int xx = WrapColumn(x + dx, w_);
            if (owner[static_cast<size_t>(yy) * w_ + xx] < 0) continue;
            for (int ch = 0; ch < 3; ++ch) sum[ch] += texture.at(xx, yy, ch);
            ++count;
          }
        }
        if (count == 0) continue;
        known.at(x, y) = 1;
        for (int ch = 0; ch < 3; ++ch) {
          dilated.at(x, y, ch) = static_cast<uint8_t>((sum[ch] + count / 2) / count);
        }
      }
    }
    FillEmptyTexels(dilated, known);
    return CapTextureSize(dilated, options_.texture.max_size);
  }

  const Ldi& ldi_;
  const LdiMeshOptions& options_;
  const int w_, h_;
  const int64_t n_;
  const Vec3 eye_;
  std::vector<Vec3> positions_;
  std::vector<double> radii_;  // Distance of positions_ from the eye (the sky radius for sky).
  std::vector<Apex> apexes_;
  std::vector<std::vector<Triangle>> triangles_;  // Per mesh layer.
  int64_t full_resolution_triangles_ = 0;
  int64_t lifted_floor_samples_ = 0;
};

}  // namespace

GeometryCompression ParseGeometryCompression(const std::string& text) {
  if (text == "none") return GeometryCompression::kNone;
  if (text == "meshopt") return GeometryCompression::kMeshopt;
  throw Error("--geometry-compression must be none or meshopt (got '" + text + "')");
}

std::string GeometryCompressionName(GeometryCompression compression) {
  return compression == GeometryCompression::kMeshopt ? "meshopt" : "none";
}

void LdiMeshOptions::Check() const {
  if (!(capture_height_m > 0.0 && capture_height_m < 100.0)) {
    throw Error("capture height must be in (0, 100) m (got " + std::to_string(capture_height_m) +
                ")");
  }
  if (!(sky_radius_m >= 10.0 && sky_radius_m <= 1e6)) {
    throw Error("--sky-radius-m must be in [10, 1e6] m");
  }
  if (!(simplify_tolerance_deg >= 0.0 && simplify_tolerance_deg <= 2.0)) {
    throw Error("--simplify-deg must be in [0, 2] degrees");
  }
  if (!(max_block_deg >= 0.0 && max_block_deg <= 90.0)) {
    throw Error("--max-block-deg must be in [0, 90] degrees");
  }
  if (!(max_eye_offset_m >= 0.0 && max_eye_offset_m <= 10.0)) {
    throw Error("the eye offset of the simplification must be in [0, 10] m");
  }
  texture.Check();
}

int64_t LdiMesh::num_triangles() const {
  int64_t total = 0;
  for (const LayerMesh& layer : layers) total += layer.num_triangles();
  return total;
}

LdiMesh BuildLdiMesh(const Ldi& ldi, const LdiMeshOptions& options) {
  options.Check();
  if (ldi.num_samples() == 0) throw Error("the LDI has no samples");
  return MeshBuilder(ldi, options).Build();
}

}  // namespace eyelevel
