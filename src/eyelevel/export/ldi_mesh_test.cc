#include "eyelevel/export/ldi_mesh.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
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

// The box room of BoxRoomLdi with a cabinet standing on its floor in front of the eye
// (x in [-0.5, 0.5] m, y in [0, 0.8] m, z in [-1.5, -0.9] m), labelled floor (1), ceiling (2),
// wall (3) and furniture (5).
testing::TwoPlaneView CabinetRoom(int width, int height) {
  testing::TwoPlaneView scene{ImageF(width, height, 3), DepthMap(width, height, 1),
                              LabelMap(width, height, 1)};
  const Eigen::Vector3d eye(0.0, kCaptureY, 0.0);
  const Eigen::Vector3d lo(-0.5, 0.0, -1.5), hi(0.5, 0.8, -0.9);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      const Eigen::Vector3d d = EquirectPixelToDirection(x, y, width, height);
      double t = BoxDepth(d, kCaptureY);
      const Eigen::Vector3d room = eye + t * d;
      uint8_t label = room.y() < 1e-6 ? 1 : room.y() > 2.6 - 1e-6 ? 2 : 3;
      // Slab test against the cabinet.
      double t0 = 0.0, t1 = std::numeric_limits<double>::infinity();
      for (int k = 0; k < 3; ++k) {
        if (std::abs(d[k]) < 1e-12) {
          if (eye[k] < lo[k] || eye[k] > hi[k]) t0 = t1 + 1.0;
          continue;
        }
        const double a = (lo[k] - eye[k]) / d[k], b = (hi[k] - eye[k]) / d[k];
        t0 = std::max(t0, std::min(a, b));
        t1 = std::min(t1, std::max(a, b));
      }
      if (t0 <= t1 && t0 < t) {
        t = t0;
        label = 5;
      }
      const Eigen::Vector3d p = eye + t * d;
      scene.depth.at(x, y) = static_cast<float>(t);
      scene.labels.at(x, y) = label;
      scene.rgb.at(x, y, 0) = static_cast<float>(0.5 + 0.4 * std::sin(3.0 * p.x()));
      scene.rgb.at(x, y, 1) =
          static_cast<float>(label == 5 ? 0.1 : 0.5 + 0.4 * std::sin(4.0 * p.y()));
      scene.rgb.at(x, y, 2) = static_cast<float>(0.5 + 0.4 * std::sin(5.0 * p.z()));
    }
  }
  return scene;
}

// Lowest vertex height over all layers of `mesh`.
double LowestVertex(const LdiMesh& mesh) {
  double lowest = std::numeric_limits<double>::infinity();
  for (const LayerMesh& m : mesh.layers) {
    for (size_t i = 1; i < m.positions.size(); i += 3)
      lowest = std::min<double>(lowest, m.positions[i]);
  }
  return lowest;
}

TEST(LdiMeshTest, NoVertexLiesBelowTheFloorBehindFurnitureStandingOnIt) {
  const int w = 256, h = 128;
  const testing::TwoPlaneView scene = CabinetRoom(w, h);
  const auto inpainter = MakeDiffusionInpainter({});
  // Without the median sharpening the captured floor stays exactly on y = 0 (the median moves
  // grazing floor samples by centimetres, and hidden samples may go as low as the captured
  // surface they continue).
  LdiBuildOptions build;
  build.discontinuities.median_radius_px = 0;
  const Ldi ldi = BuildLdi({scene.rgb, ColorEncoding::kSrgb}, scene.depth, &scene.labels, nullptr,
                           *inpainter, build);
  ASSERT_GE(ldi.num_layers(), 2);
  // The LDI itself puts hidden samples below the floor (what the mesh showed before): the
  // inpainted wall and floor behind the cabinet continue past the floor line.
  int below = 0;
  for (const LdiSample& s : ldi.samples()) {
    if (s.layer == 0 || !std::isfinite(s.depth_m)) continue;
    below += kCaptureY + s.depth_m * EquirectPixelToDirection(s.x, s.y, w, h).y() < -0.01;
  }
  ASSERT_GT(below, 0);
  for (double tolerance : {0.0, 0.088}) {
    LdiMeshOptions o = Unsimplified();
    o.simplify_tolerance_deg = tolerance;
    const LdiMesh mesh = BuildLdiMesh(ldi, o);
    ASSERT_GE(mesh.layers.size(), 2u);
    EXPECT_GT(mesh.layers[1].num_triangles(), 0);
    EXPECT_GE(mesh.lifted_floor_samples, below);
    EXPECT_GT(LowestVertex(mesh), -1e-4) << "tolerance " << tolerance;
  }
  // Without floor labels nothing says where a floor is: the samples stay where the LDI has them.
  LabelMap no_floor = scene.labels;
  for (uint8_t& label : no_floor.values()) label = label == 1 ? 3 : label;
  const Ldi unlabelled = BuildLdi({scene.rgb, ColorEncoding::kSrgb}, scene.depth, &no_floor,
                                  nullptr, *inpainter, build);
  const LdiMesh kept = BuildLdiMesh(unlabelled, Unsimplified());
  EXPECT_EQ(kept.lifted_floor_samples, 0);
}

// A box room LDI with its floor labelled, and a hidden two-sample strip in row y behind
// columns x and x + 1, linked down from the captured samples of row y - 1 (its anchors) and to
// each other: depth places it `hidden_y` metres high. When anchor_y is set, the anchors are
// moved along their rays to that height first (a captured drop below the floor).
Ldi RoomWithHiddenStrip(int x, int y, double hidden_y, std::optional<double> anchor_y) {
  const int w = 64, h = 32;
  Ldi ldi = BoxRoomLdi(w, h);
  for (int32_t i = 0; i < w * h; ++i) {
    LdiSample& s = ldi.sample(i);
    if (kCaptureY + s.depth_m * EquirectPixelToDirection(s.x, s.y, w, h).y() < 1e-6) s.label = 1;
  }
  auto depth_at = [&](int px, int py, double height) {
    return static_cast<float>((kCaptureY - height) / -EquirectPixelToDirection(px, py, w, h).y());
  };
  std::array<int32_t, 2> strip{};
  for (int k = 0; k < 2; ++k) {
    const int32_t anchor = (y - 1) * w + x + k;
    if (anchor_y) ldi.sample(anchor).depth_m = depth_at(x + k, y - 1, *anchor_y);
    LdiSample s;
    s.x = x + k;
    s.y = y;
    s.layer = 1;
    s.label = 1;
    s.depth_m = depth_at(x + k, y, hidden_y);
    s.rgb = {0.5f, 0.5f, 0.5f};
    strip[k] = ldi.AddSample(s);
    ldi.Link(anchor, kLinkDown, strip[k]);
  }
  ldi.Link(strip[0], kLinkRight, strip[1]);
  ldi.Validate();
  return ldi;
}

// Heights of layer 1's vertices in row y.
std::vector<double> HeightsInRow(const LdiMesh& mesh, int y, int h) {
  std::vector<double> heights;
  const LayerMesh& m = mesh.layers.at(1);
  for (int64_t v = 0; v < m.num_vertices(); ++v) {
    if (std::abs(m.uvs[2 * v + 1] * h - 0.5 - y) < 1e-3) heights.push_back(m.positions[3 * v + 1]);
  }
  return heights;
}

TEST(LdiMeshTest, HiddenSamplesAreLiftedToTheFloorUnlessTheCaptureGoesLowerThere) {
  const int x = 10, y = 26, h = 32;  // Row 26 of 32 looks 59 degrees down, onto the floor.
  struct Case {
    double hidden_y;
    std::optional<double> anchor_y;
    double expected_y;
    int lifted;
  };
  for (const Case& c : {Case{-0.15, std::nullopt, 0.0, 2},  // Below a floor: lifted onto it.
                        Case{0.2, std::nullopt, 0.2, 0},    // Above it: left alone.
                        Case{-0.3, -0.5, -0.3, 0},     // The captured ground drops lower: kept.
                        Case{-0.8, -0.5, -0.5, 2}}) {  // Below that drop: lifted to its height.
    const LdiMesh mesh =
        BuildLdiMesh(RoomWithHiddenStrip(x, y, c.hidden_y, c.anchor_y), Unsimplified());
    EXPECT_EQ(mesh.lifted_floor_samples, c.lifted) << "hidden at " << c.hidden_y;
    const std::vector<double> heights = HeightsInRow(mesh, y, h);
    ASSERT_EQ(heights.size(), 2u) << "hidden at " << c.hidden_y;
    for (double height : heights) EXPECT_NEAR(height, c.expected_y, 1e-5) << c.hidden_y;
  }
}

TEST(LdiMeshTest, LayerTexturesAreFilledEverywhereAndCappedInSize) {
  const int w = 256, h = 128;
  const testing::TwoPlaneView capture = testing::RenderTwoPlanes(kCaptureY, w, h);
  const auto inpainter = MakeDiffusionInpainter({});
  const Ldi ldi = BuildLdi({capture.rgb, ColorEncoding::kSrgb}, capture.depth, &capture.labels,
                           nullptr, *inpainter, {});
  LdiMeshOptions o = Unsimplified();
  const LdiMesh full = BuildLdiMesh(ldi, o);
  ASSERT_GE(full.layers.size(), 2u);
  // The hidden layer's texture has no black background left for mipmaps to pull in: the scene
  // has no black, so every texel is a blend of the layer's colours.
  const ImageU8& hidden = full.layers[1].texture;
  ASSERT_EQ(hidden.width(), w);
  int black = 0;
  for (int yy = 0; yy < h; ++yy) {
    for (int xx = 0; xx < w; ++xx) {
      black += hidden.at(xx, yy, 0) + hidden.at(xx, yy, 1) + hidden.at(xx, yy, 2) < 30;
    }
  }
  EXPECT_EQ(black, 0);
  o.texture.max_size = 100;
  const LdiMesh capped = BuildLdiMesh(ldi, o);
  ASSERT_EQ(capped.layers.size(), full.layers.size());
  for (const LayerMesh& layer : capped.layers) {
    EXPECT_EQ(layer.texture.width(), 100);
    EXPECT_EQ(layer.texture.height(), 50);
  }
  // Same geometry and texture coordinates: only the texel grid changed.
  EXPECT_EQ(capped.layers[1].uvs, full.layers[1].uvs);
  EXPECT_EQ(capped.layers[1].positions, full.layers[1].positions);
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
  o = LdiMeshOptions{};
  o.texture.max_size = 8;
  EXPECT_NE(ErrorMessage([&] { o.Check(); }).find("--max-texture"), std::string::npos);
}

}  // namespace
}  // namespace eyelevel
