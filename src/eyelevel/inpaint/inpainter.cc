#include "eyelevel/inpaint/inpainter.h"

#include <cmath>
#include <string>

namespace eyelevel {
namespace {

// Throws Error unless `image` has the expected channel count and the given size.
template <typename T>
void CheckField(const Image<T>& image, const char* field, int channels, int width, int height) {
  if (image.channels() != channels) {
    throw Error("inpaint region: " + std::string(field) + " has " +
                std::to_string(image.channels()) + " channels, expected " +
                std::to_string(channels));
  }
  if (image.width() != width || image.height() != height) {
    throw Error("inpaint region: " + std::string(field) + " is " + std::to_string(image.width()) +
                "x" + std::to_string(image.height()) + ", expected " + std::to_string(width) + "x" +
                std::to_string(height) + " (the context's size)");
  }
}

}  // namespace

void InpaintRegion::Check() const {
  const int w = context.width();
  const int h = context.height();
  CheckField(context, "context", 1, w, h);
  CheckField(color, "color", 3, w, h);
  CheckField(depth, "depth", 1, w, h);
  CheckField(hole, "hole", 1, w, h);
  CheckField(edges, "edges", 1, w, h);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      if (hole.at(x, y) != 0 && context.at(x, y) != 0) {
        throw Error("inpaint region: hole and context overlap at pixel (" + std::to_string(x) +
                    ", " + std::to_string(y) + ")");
      }
    }
  }
}

InpainterKind ParseInpainterKind(const std::string& text) {
  for (InpainterKind kind :
       {InpainterKind::kLearned, InpainterKind::kExemplar, InpainterKind::kDiffusion}) {
    if (text == InpainterKindName(kind)) return kind;
  }
  throw Error("unknown inpainter '" + text + "' (valid choices: learned, exemplar, diffusion)");
}

std::string_view InpainterKindName(InpainterKind kind) {
  switch (kind) {
    case InpainterKind::kLearned:
      return "learned";
    case InpainterKind::kExemplar:
      return "exemplar";
    case InpainterKind::kDiffusion:
      return "diffusion";
  }
  EL_UNREACHABLE();
}

void InpainterOptions::Check() const {
  if (seed < 0) {
    throw Error("inpainter seed must be >= 0 (got " + std::to_string(seed) + ")");
  }
}

}  // namespace eyelevel
