#include "eyelevel/export/ldi_mesh.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include <Eigen/Geometry>

#include "eyelevel/geometry/sphere.h"
#include "eyelevel/inpaint/diffusion.h"
#include "eyelevel/ldi/builder.h"
#include "eyelevel/ldi/test_scene.h"
#include "eyelevel/render/ldi_render.h"
#include "eyelevel/render/sphere_rasterizer.h"
#include "eyelevel/util/error.h"
#include "eyelevel/util/test_support.h"

namespace eyelevel {
namespace {

constexpr double kCaptureY = 1.5;

// Distance along unit direction d from an eye at height eye_y (x = z = 0) to the box room below.
double BoxDepth(const Eigen::Vector3d& d, double eye_y) {
  double t = std::numeric_limits<double>::infinity();
  if (d.x() > 0) t = std::min(t, 2.0 / d.x());
  if (d.x() < 0) t = std::min(t, -2.0 / d.x());
  if (d.z() > 0) t = std::min(t, 3.0 / d.z());
  if (d.z() < 0) t = std::min(t, -2.5 / d.z());
  if (d.y() > 0) t = std::min(t, (2.6 - eye_y) / d.y());
  if (d.y() < 0) t = std::min(t, -eye_y / d.y());
  return t;
}

// A closed box room around the eye (floor y = 0, ceiling 2.6 m, walls at x = +-2 m and
// z = -2.5 / +3 m; the eye at (0, kCaptureY, 0)), textured by its world position: planar
// everywhere, so every block away from the corners is simplifiable.
Ldi BoxRoomLdi(int width, int height) {
  ImageF rgb(width, height, 3);
  DepthMap depth(width, height, 1);
  LabelMap labels(width, height, 1);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      const Eigen::Vector3d d = EquirectPixelToDirection(x, y, width, height);
      const double t = BoxDepth(d, kCaptureY);
      depth.at(x, y) = static_cast<float>(t);
      const Eigen::Vector3d p = t * d;
      rgb.at(x, y, 0) = static_cast<float>(0.5 + 0.4 * std::sin(3.0 * p.x()));
      rgb.at(x, y, 1) = static_cast<float>(0.5 + 0.4 * std::sin(4.0 * p.y()));
      rgb.at(x, y, 2) = static_cast<float>(0.5 + 0.4 * std::sin(5.0 * p.z()));
      labels.at(x, y) = 3;
    }
  }
  return Ldi::FromImage(rgb, ColorEncoding::kSrgb, depth, labels);
}

Eigen::Vector3d Position(const LayerMesh& m, uint32_t v) {
  return {m.positions[3 * v], m.positions[3 * v + 1], m.positions[3 * v + 2]};
}

// Rasterizes every layer of `mesh` on the sphere around the eye at height eye_y (world), into a
// depth panorama (+inf where no triangle is hit).
DepthMap RasterizeMesh(const LdiMesh& mesh, double eye_y, int width, int height) {
  SphereRasterizer raster(width, height);
  const Eigen::Vector3d eye(0.0, eye_y, 0.0);
  uint32_t id = 0;
  for (const LayerMesh& m : mesh.layers) {
    for (size_t t = 0; t + 2 < m.indices.size(); t += 3, ++id) {
      raster.Rasterize(id, MakeRasterVertex(Position(m, m.indices[t]) - eye),
                       MakeRasterVertex(Position(m, m.indices[t + 1]) - eye),
                       MakeRasterVertex(Position(m, m.indices[t + 2]) - eye));
    }
  }
  DepthMap depth(width, height, 1);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) depth.at(x, y) = raster.DepthAt(x, y);
  }
  return depth;
}

LdiMeshOptions Unsimplified() {
  LdiMeshOptions o;
  o.capture_height_m = kCaptureY;
  o.simplify_tolerance_deg = 0.0;
  return o;
}

TEST(LdiMeshTest, AFullyLinkedLayerGivesTwoTrianglesPerQuadAndClosedPoles) {
  const int w = 64, h = 32;
  const LdiMesh mesh = BuildLdiMesh(BoxRoomLdi(w, h), Unsimplified());
  ASSERT_EQ(mesh.layers.size(), 1u);
  // Two per pixel quad between rows (wrapping over the seam) and one per pole-cap wedge.
  EXPECT_EQ(mesh.layers[0].num_triangles(), 2 * w * (h - 1) + 2 * w);
  EXPECT_EQ(mesh.full_resolution_triangles, mesh.layers[0].num_triangles());
  EXPECT_EQ(mesh.layers[0].texture.width(), w);
  EXPECT_EQ(mesh.layers[0].texture.channels(), 3);
}

TEST(LdiMeshTest, VerticesLieAtTheSamplesInTheFloorOriginFrame) {
  const int w = 64, h = 32;
  const Ldi ldi = BoxRoomLdi(w, h);
  const LdiMesh mesh = BuildLdiMesh(ldi, Unsimplified());
  const LayerMesh& m = mesh.layers[0];
  int checked = 0;
  for (int64_t v = 0; v < m.num_vertices(); ++v) {
    const double u = m.uvs[2 * v], t = m.uvs[2 * v + 1];
    const double px = u * w - 0.5, py = t * h - 0.5;
    if (std::abs(py - std::round(py)) > 1e-4) continue;  // A pole-cap apex.
    const int x = WrapColumn(static_cast<int>(std::lround(px)), w);
    const int y = static_cast<int>(std::lround(py));
    const LdiSample& s = ldi.sample(y * w + x);
    const Eigen::Vector3d expected =
        Eigen::Vector3d(0.0, kCaptureY, 0.0) + s.depth_m * EquirectPixelToDirection(x, y, w, h);
    EXPECT_LT((Position(m, static_cast<uint32_t>(v)) - expected).norm(), 1e-5)
        << "pixel " << x << "," << y;
    ++checked;
  }
  // Every sample, and column 0 once more with u + 1 for the quads across the seam.
  EXPECT_EQ(checked, w * h + h);
}

TEST(LdiMeshTest, TrianglesFaceTheEyeCounterClockwise) {
  const LdiMesh mesh = BuildLdiMesh(BoxRoomLdi(64, 32), LdiMeshOptions{kCaptureY});
  const Eigen::Vector3d eye(0.0, kCaptureY, 0.0);
  const LayerMesh& m = mesh.layers[0];
  int facing = 0, degenerate = 0;
  for (size_t t = 0; t < m.indices.size(); t += 3) {
    const Eigen::Vector3d a = Position(m, m.indices[t]), b = Position(m, m.indices[t + 1]),
                          c = Position(m, m.indices[t + 2]);
    const Eigen::Vector3d n = (b - a).cross(c - a);
    if (n.norm() < 1e-9) {
      ++degenerate;
      continue;
    }
    const double cosine = n.normalized().dot((eye - a).normalized());
    EXPECT_GT(cosine, 0.0) << "triangle " << t / 3;
    facing += cosine > 0.0;
  }
  EXPECT_GT(facing, 1000);
  EXPECT_EQ(degenerate, 0);
}

TEST(LdiMeshTest, TheMeshIsWatertightAndSeenFromTheCaptureEyeReproducesTheDepth) {
  const int w = 128, h = 64;
  const Ldi ldi = BoxRoomLdi(w, h);
  for (double tolerance : {0.0, 0.088}) {
    LdiMeshOptions o = Unsimplified();
    o.simplify_tolerance_deg = tolerance;
    const LdiMesh mesh = BuildLdiMesh(ldi, o);
    // A slightly raised eye: rays do not pass exactly through the vertices.
    const double dy = 0.01;
    const DepthMap seen = RasterizeMesh(mesh, kCaptureY + dy, w, h);
    int holes = 0;
    double worst = 0.0;
    for (int y = 0; y < h; ++y) {
      for (int x = 0; x < w; ++x) {
        if (!std::isfinite(seen.at(x, y))) {
          ++holes;
          continue;
        }
        // The true box depth from the raised eye along this pixel's ray.
        const double t = BoxDepth(EquirectPixelToDirection(x, y, w, h), kCaptureY + dy);
        worst = std::max(worst, std::abs(seen.at(x, y) - t) / t);
      }
    }
    EXPECT_EQ(holes, 0) << "tolerance " << tolerance;
    // Within a pixel's worth of chord error near the room's corners and the poles.
    EXPECT_LT(worst, 0.05) << "tolerance " << tolerance;
  }
}

TEST(LdiMeshTest, PlanarRegionsAreMergedWithinTheTolerance) {
  const int w = 512, h = 256;
  const Ldi ldi = BoxRoomLdi(w, h);
  LdiMeshOptions o = Unsimplified();
  const LdiMesh full = BuildLdiMesh(ldi, o);
  o.simplify_tolerance_deg = 0.088;  // A quarter of a 1024-wide pixel, an eighth here.
  const LdiMesh simplified = BuildLdiMesh(ldi, o);
  EXPECT_EQ(simplified.full_resolution_triangles, full.num_triangles());
  EXPECT_LT(simplified.num_triangles(), full.num_triangles() / 3)
      << simplified.num_triangles() << " of " << full.num_triangles();
  // Seen from a moved eye, the simplified mesh differs from the full one by less than a few
  // tolerances in angle, i.e. in relative depth.
  const double dy = 0.25;
  const DepthMap a = RasterizeMesh(full, kCaptureY + dy, w, h);
  const DepthMap b = RasterizeMesh(simplified, kCaptureY + dy, w, h);
  std::vector<double> errors;
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      ASSERT_TRUE(std::isfinite(b.at(x, y))) << "hole at " << x << "," << y;
      errors.push_back(std::abs(a.at(x, y) - b.at(x, y)) / a.at(x, y));
    }
  }
  std::sort(errors.begin(), errors.end());
  const double tolerance_rad = DegToRad(0.088);
  EXPECT_LT(errors[errors.size() / 2], tolerance_rad);
  EXPECT_LT(errors[errors.size() * 99 / 100], 20 * tolerance_rad);
}

TEST(LdiMeshTest, NoTriangleSpansACutAndTheInpaintedLayerFillsTheDisocclusion) {
  const int w = 256, h = 128;
  const testing::TwoPlaneView capture = testing::RenderTwoPlanes(kCaptureY, w, h);
  const auto inpainter = MakeDiffusionInpainter({});
  const Ldi ldi = BuildLdi({capture.rgb, ColorEncoding::kSrgb}, capture.depth, &capture.labels,
                           nullptr, *inpainter, {});
  ASSERT_GE(ldi.num_layers(), 2);
  LdiMeshOptions o = Unsimplified();
  const LdiMesh mesh = BuildLdiMesh(ldi, o);
  ASSERT_GE(mesh.layers.size(), 2u);
  EXPECT_GT(mesh.layers[1].num_triangles(), 100);
  // Every triangle edge between samples is an LDI link (or the diagonal of two links through a
  // common corner): none crosses a cut, the connectivity the renderer draws.
  const Ldi::PixelIndex index = ldi.BuildPixelIndex();
  auto sample_of = [&](const LayerMesh& m, uint32_t v) -> int32_t {
    const double px = m.uvs[2 * v] * w - 0.5, py = m.uvs[2 * v + 1] * h - 0.5;
    if (std::abs(py - std::round(py)) > 1e-4) return -1;  // A pole-cap apex.
    const int p =
        static_cast<int>(std::lround(py)) * w + WrapColumn(static_cast<int>(std::lround(px)), w);
    const Eigen::Vector3d at = Position(m, v);
    for (int32_t k = index.offsets[p]; k < index.offsets[p + 1]; ++k) {
      const int32_t i = index.samples[k];
      const LdiSample& s = ldi.sample(i);
      const double r = std::isfinite(s.depth_m) ? s.depth_m : o.sky_radius_m;
      const Eigen::Vector3d expected =
          Eigen::Vector3d(0, kCaptureY, 0) + r * EquirectPixelToDirection(s.x, s.y, w, h);
      if ((expected - at).norm() < 1e-3 * r) return i;
    }
    ADD_FAILURE() << "vertex " << v << " is no sample of pixel " << p;
    return -1;
  };
  auto linked = [&](int32_t a, int32_t b) {
    for (int32_t l : ldi.sample(a).link) {
      if (l == b) return true;
    }
    return false;
  };
  int64_t edges = 0;
  for (const LayerMesh& m : mesh.layers) {
    for (size_t t = 0; t < m.indices.size(); t += 3) {
      for (int k = 0; k < 3; ++k) {
        const int32_t a = sample_of(m, m.indices[t + k]);
        const int32_t b = sample_of(m, m.indices[t + (k + 1) % 3]);
        if (a < 0 || b < 0) continue;
        ++edges;
        if (linked(a, b)) continue;
        bool via_corner = false;
        for (int32_t c : ldi.sample(a).link) via_corner |= c >= 0 && linked(c, b);
        EXPECT_TRUE(via_corner) << "edge " << a << "-" << b << " crosses a cut";
      }
    }
  }
  EXPECT_GT(edges, 3 * w * h);
  // Seen from a raised eye, the mesh shows the same depth as the LDI renderer.
  for (double dy : {0.25, -0.25}) {
    LdiRenderOptions r;
    r.shift_m = dy;
    r.fill_holes = false;
    const LdiRenderResult rendered = RenderLdi(ldi, r);
    const DepthMap seen = RasterizeMesh(mesh, kCaptureY + dy, w, h);
    int compared = 0, agree = 0;
    for (int y = 0; y < h; ++y) {
      for (int x = 0; x < w; ++x) {
        const float a = rendered.depth.at(x, y), b = seen.at(x, y);
        if (rendered.hole_mask.at(x, y) || !std::isfinite(a) || !std::isfinite(b)) continue;
        ++compared;
        agree += std::abs(a - b) < 0.02 * a;
      }
    }
    EXPECT_GT(compared, w * h / 3);
    EXPECT_GT(agree, 0.98 * compared) << "dy " << dy << ": " << agree << " of " << compared;
  }
}

TEST(LdiMeshTest, TexturesHoldTheLayersColoursInSrgbAlsoInsideMergedBlocks) {
  const int w = 256, h = 128;
  const Ldi ldi = BoxRoomLdi(w, h);
  for (double tolerance : {0.0, 1.0}) {
    LdiMeshOptions o = Unsimplified();
    o.simplify_tolerance_deg = tolerance;  // 1 degree: coarse, so that most cells are merged.
    o.max_block_deg = 22.5;                // 16 pixels.
    const LdiMesh mesh = BuildLdiMesh(ldi, o);
    if (tolerance > 0.0) {
      ASSERT_LT(mesh.num_triangles(), mesh.full_resolution_triangles / 2);
    }
    int wrong = 0;
    for (int y = 0; y < h; ++y) {
      for (int x = 0; x < w; ++x) {
        const LdiSample& s = ldi.sample(y * w + x);
        for (int c = 0; c < 3; ++c) {
          wrong += mesh.layers[0].texture.at(x, y, c) != std::lround(s.rgb[c] * 255.0f);
        }
      }
    }
    EXPECT_EQ(wrong, 0) << "tolerance " << tolerance;
  }
}

TEST(LdiMeshTest, BadOptionsAreRejected) {
  LdiMeshOptions o;
  o.capture_height_m = -1.0;
  EXPECT_NE(ErrorMessage([&] { o.Check(); }).find("capture height"), std::string::npos);
  o = LdiMeshOptions{};
  o.max_block_deg = -1.0;
  EXPECT_NE(ErrorMessage([&] { o.Check(); }).find("--max-block-deg"), std::string::npos);
  o = LdiMeshOptions{};
  o.simplify_tolerance_deg = -0.1;
  EXPECT_NE(ErrorMessage([&] { o.Check(); }).find("--simplify-deg"), std::string::npos);
}

}  // namespace
}  // namespace eyelevel
