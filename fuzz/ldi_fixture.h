// A tiny, valid two-layer LDI (8 x 4 pixels) for the LDI targets and the seed generator: layer 0
// covers every pixel with a depth step between columns 3 and 4; layer 1 holds two inpainted
// samples behind the step at row 1, linked to each other and to layer 0 across the cut, with
// mattes, labels and sky, so every layer file and every branch of LoadLdi's link restoring has
// something to read.
#pragma once

#include <cmath>
#include <filesystem>
#include <limits>

#include "eyelevel/image/image.h"
#include "eyelevel/ldi/ldi.h"
#include "eyelevel/ldi/ldi_io.h"

namespace eyelevel::fuzz {

inline constexpr int kFixtureWidth = 8;
inline constexpr int kFixtureHeight = 4;

inline Ldi MakeFixtureLdi() {
  const int w = kFixtureWidth, h = kFixtureHeight;
  ImageF color(w, h, 3);
  DepthMap depth(w, h, 1);
  LabelMap labels(w, h, 1);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      for (int c = 0; c < 3; ++c) color.at(x, y, c) = static_cast<float>((x + 2 * y + c) % 7) / 6;
      // Near wall left of the step, far wall right of it; the top row is sky.
      depth.at(x, y) = y == 0 ? std::numeric_limits<float>::infinity() : (x < 4 ? 1.5f : 4.0f);
      labels.at(x, y) = y == 0 ? 4 : (x < 4 ? 5 : 3);
    }
  }
  Ldi ldi = Ldi::FromImage(color, ColorEncoding::kSrgb, depth, labels);
  // Cut the step at row 1 and put two background samples behind the near side.
  const int32_t near = 1 * w + 3, far = 1 * w + 4;
  ldi.Unlink(near, kLinkRight);
  ldi.sample(near).matte = {40, 200};
  LdiSample s;
  s.depth_m = 4.0f;
  s.label = 3;
  s.layer = 1;
  s.y = 1;
  s.x = 2;
  s.rgb = {0.2f, 0.4f, 0.6f};
  const int32_t a = ldi.AddSample(s);
  s.x = 3;
  s.rgb = {0.3f, 0.5f, 0.7f};
  const int32_t b = ldi.AddSample(s);
  ldi.Link(a, kLinkRight, b);
  ldi.Link(b, kLinkRight, far);
  ldi.Validate();
  return ldi;
}

// Writes the fixture to the LDI folder `path` (SaveLdi's layout and manifest).
inline void SaveFixtureLdi(const std::filesystem::path& path) {
  LdiMetadata metadata;
  metadata.source = "fuzz fixture";
  metadata.capture_height_m = 1.4;
  metadata.inpainter = "none";
  metadata.max_shift_m = 0.25;
  SaveLdi(path, MakeFixtureLdi(), metadata);
}

}  // namespace eyelevel::fuzz
