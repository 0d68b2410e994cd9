// Test scenes shared by the inpainter suites (header-only; include from *_test.cc files only).
// A scene is a background with known colour and depth everywhere (the ground truth), seen in a
// region where a foreground occludes part of it: the background pixels next to the foreground's
// silhouette, under the foreground, are the hole; the rest of the foreground is unknown and holds
// outlier values (pure red at 0.5 m) that must never reach the fill.
#pragma once

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <functional>
#include <limits>
#include <span>

#include "eyelevel/inpaint/inpainter.h"

namespace eyelevel::testing_util {

enum class PixelKind : uint8_t { kContext, kHole, kUnknown };

struct Scene {
  InpaintRegion region;  // Input: hole colour and depth NaN, unknown pixels red at 0.5 m.
  ImageF truth_color;    // Background colour at every pixel.
  DepthMap truth_depth;  // Background depth at every pixel.
};

using ColorFn = std::function<void(int x, int y, float rgb[3])>;
using KindFn = std::function<PixelKind(int x, int y)>;

// Disparity 0.25 + 0.002 x + 0.001 y per metre: a tilted background plane (depth 1.6 .. 4 m on
// a 128 x 128 region), affine in disparity as a plane seen by a pinhole camera.
inline float PlaneDepthM(int x, int y) { return 1.0f / (0.25f + 0.002f * x + 0.001f * y); }

inline constexpr float kOutlierDepthM = 0.5f;

inline Scene MakeScene(int width, int height, const KindFn& kind, const ColorFn& color) {
  Scene scene;
  InpaintRegion& r = scene.region;
  r.color = ImageF(width, height, 3);
  r.depth = DepthMap(width, height, 1);
  r.context = ImageU8(width, height, 1, 0);
  r.hole = ImageU8(width, height, 1, 0);
  r.edges = ImageU8(width, height, 1, 0);
  scene.truth_color = ImageF(width, height, 3);
  scene.truth_depth = DepthMap(width, height, 1);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      color(x, y, scene.truth_color.pixel(x, y));
      scene.truth_depth.at(x, y) = PlaneDepthM(x, y);
      switch (kind(x, y)) {
        case PixelKind::kContext:
          r.context.at(x, y) = 1;
          for (int c = 0; c < 3; ++c) r.color.at(x, y, c) = scene.truth_color.at(x, y, c);
          r.depth.at(x, y) = scene.truth_depth.at(x, y);
          break;
        case PixelKind::kHole:
          r.hole.at(x, y) = 1;
          for (int c = 0; c < 3; ++c) r.color.at(x, y, c) = nan;
          r.depth.at(x, y) = nan;
          break;
        case PixelKind::kUnknown:
          r.color.at(x, y, 0) = 1.0f;
          r.color.at(x, y, 1) = 0.0f;
          r.color.at(x, y, 2) = 0.0f;
          r.depth.at(x, y) = kOutlierDepthM;
          break;
      }
    }
  }
  r.edges = ContextDepthEdges(r.depth, r.context);
  return scene;
}

// Columns [0, hole_begin) context, [hole_begin, hole_end) hole, the rest unknown.
inline KindFn Band(int hole_begin, int hole_end) {
  return [=](int x, int) {
    if (x < hole_begin) return PixelKind::kContext;
    return x < hole_end ? PixelKind::kHole : PixelKind::kUnknown;
  };
}

// A foreground disk (centre cx, cy, radius r): its outer ring of width `ring` is the hole, its
// inside unknown, everything outside context.
inline KindFn Disk(float cx, float cy, float r, float ring) {
  return [=](int x, int y) {
    const float d =
        std::hypot(static_cast<float>(x) + 0.5f - cx, static_cast<float>(y) + 0.5f - cy);
    if (d >= r) return PixelKind::kContext;
    return d >= r - ring ? PixelKind::kHole : PixelKind::kUnknown;
  };
}

inline ColorFn Flat(float r, float g, float b) {
  return [=](int, int, float rgb[3]) {
    rgb[0] = r;
    rgb[1] = g;
    rgb[2] = b;
  };
}

// Two-colour checkerboard of square side `side` px, with a soft horizontal shading.
inline ColorFn Checker(int side) {
  return [=](int x, int y, float rgb[3]) {
    const bool odd = ((x / side) + (y / side)) % 2 == 1;
    const float shade = 0.05f * static_cast<float>(y % 16) / 16.0f;
    rgb[0] = (odd ? 0.85f : 0.15f) + shade;
    rgb[1] = (odd ? 0.75f : 0.30f) + shade;
    rgb[2] = (odd ? 0.20f : 0.65f) + shade;
  };
}

// Diagonal stripes of period `period` px.
inline ColorFn Stripes(int period) {
  return [=](int x, int y, float rgb[3]) {
    const bool on = ((x + y) % period) < period / 2;
    rgb[0] = on ? 0.9f : 0.2f;
    rgb[1] = on ? 0.9f : 0.4f;
    rgb[2] = on ? 0.8f : 0.3f;
  };
}

// Oblique sinusoidal grating (period 7.3 px at 30 degrees, so no patch repeats exactly) with
// per-pixel hash noise of amplitude 0.04: a texture with a dominant period but no exact copies.
inline ColorFn NoisyGrating() {
  return [](int x, int y, float rgb[3]) {
    const float phase = 6.2831853f * (0.866f * x + 0.5f * y) / 7.3f;
    uint32_t hash = static_cast<uint32_t>(x) * 73856093u ^ static_cast<uint32_t>(y) * 19349663u;
    hash = (hash ^ (hash >> 13)) * 0x5bd1e995u;
    const float noise = 0.04f * (static_cast<float>(hash >> 8 & 0xffff) / 65535.0f - 0.5f);
    const float v = 0.5f + 0.35f * std::sin(phase);
    rgb[0] = v + noise;
    rgb[1] = 0.8f * v + 0.1f + noise;
    rgb[2] = 0.3f + 0.4f * (1.0f - v) + noise;
  };
}

inline int CountHole(const InpaintRegion& region) {
  int n = 0;
  for (uint8_t v : region.hole.values()) n += v != 0;
  return n;
}

// Expects every non-hole pixel of `after` to equal `before` bit for bit (colour and depth).
inline void ExpectNonHoleUnchanged(const InpaintRegion& before, const InpaintRegion& after) {
  int changed = 0;
  for (int y = 0; y < before.height(); ++y) {
    for (int x = 0; x < before.width(); ++x) {
      if (before.hole.at(x, y)) continue;
      const bool same =
          std::memcmp(before.color.pixel(x, y), after.color.pixel(x, y), 3 * sizeof(float)) == 0 &&
          std::memcmp(before.depth.pixel(x, y), after.depth.pixel(x, y), sizeof(float)) == 0;
      if (!same && changed++ < 5)
        ADD_FAILURE() << "non-hole pixel (" << x << ", " << y << ") changed";
    }
  }
  EXPECT_EQ(changed, 0);
}

// Expects every hole pixel to hold a finite colour in [0, 1] and a finite depth > 0.
inline void ExpectHoleFilled(const InpaintRegion& region) {
  int bad = 0;
  for (int y = 0; y < region.height(); ++y) {
    for (int x = 0; x < region.width(); ++x) {
      if (!region.hole.at(x, y)) continue;
      bool ok = std::isfinite(region.depth.at(x, y)) && region.depth.at(x, y) > 0.0f;
      for (int c = 0; c < 3; ++c) {
        const float v = region.color.at(x, y, c);
        ok = ok && std::isfinite(v) && v >= 0.0f && v <= 1.0f;
      }
      if (!ok && bad++ < 5) {
        ADD_FAILURE() << "hole pixel (" << x << ", " << y << "): depth " << region.depth.at(x, y)
                      << ", colour " << region.color.at(x, y, 0) << " " << region.color.at(x, y, 1)
                      << " " << region.color.at(x, y, 2);
      }
    }
  }
  EXPECT_EQ(bad, 0);
}

// Largest relative depth error |d - truth| / truth over the hole.
inline double MaxHoleDepthRelError(const InpaintRegion& region, const DepthMap& truth) {
  double worst = 0.0;
  for (int y = 0; y < region.height(); ++y) {
    for (int x = 0; x < region.width(); ++x) {
      if (!region.hole.at(x, y)) continue;
      const double rel = std::abs(region.depth.at(x, y) - truth.at(x, y)) / truth.at(x, y);
      worst = std::isnan(rel) ? std::numeric_limits<double>::infinity() : std::max(worst, rel);
    }
  }
  return worst;
}

// Largest colour distance (max over channels) of a hole pixel from the colour (r, g, b).
inline double MaxHoleColorError(const InpaintRegion& region, float r, float g, float b) {
  double worst = 0.0;
  const float ref[3] = {r, g, b};
  for (int y = 0; y < region.height(); ++y) {
    for (int x = 0; x < region.width(); ++x) {
      if (!region.hole.at(x, y)) continue;
      for (int c = 0; c < 3; ++c) {
        worst = std::max(worst, static_cast<double>(std::abs(region.color.at(x, y, c) - ref[c])));
      }
    }
  }
  return worst;
}

// Sets every unknown pixel (neither context nor hole) to another outlier: green at 40 m.
inline void RepaintUnknown(InpaintRegion& region) {
  for (int y = 0; y < region.height(); ++y) {
    for (int x = 0; x < region.width(); ++x) {
      if (region.hole.at(x, y) || region.context.at(x, y)) continue;
      region.color.at(x, y, 0) = 0.0f;
      region.color.at(x, y, 1) = 1.0f;
      region.color.at(x, y, 2) = 0.0f;
      region.depth.at(x, y) = 40.0f;
    }
  }
}

// Runs the depth then the colour pass of `inpainter` on one region.
inline void Inpaint(const Inpainter& inpainter, InpaintRegion& region) {
  inpainter.InpaintDepth(std::span<InpaintRegion>(&region, 1));
  inpainter.InpaintColor(std::span<InpaintRegion>(&region, 1));
}

// True when two regions hold bit-identical colour and depth.
inline bool SameBits(const InpaintRegion& a, const InpaintRegion& b) {
  return a.color.values() == b.color.values() && a.depth.values() == b.depth.values();
}

}  // namespace eyelevel::testing_util
