#include "eyelevel/pipeline/methods.h"

#include <cstring>
#include <functional>
#include <map>
#include <memory>
#include <optional>

#include "eyelevel/inpaint/inpainter.h"
#include "eyelevel/ldi/builder.h"
#include "eyelevel/render/ldi_render.h"
#include "eyelevel/render/parallax.h"
#include "eyelevel/util/error.h"

namespace eyelevel {
namespace {

// Hash of an image's bytes, so the LDI method knows when a new capture arrives.
size_t HashValues(const float* data, size_t count) {
  size_t h = 1469598103934665603ull;
  for (size_t i = 0; i < count; ++i) {
    uint32_t bits;
    std::memcpy(&bits, &data[i], sizeof(bits));
    h = (h ^ bits) * 1099511628211ull;
  }
  return h;
}

// The LDI method with inpainter `kind`: builds the capture's LDI once (for the largest shift
// asked for so far, at least 0.5 m) and renders every shift from it.
ViewSynthesisMethod LdiMethod(InpainterKind kind) {
  struct State {
    std::unique_ptr<Inpainter> inpainter;
    std::optional<Ldi> ldi;
    size_t key = 0;
    double max_shift_m = 0.0;
  };
  auto state = std::make_shared<State>();
  return [state, kind](const MethodInput& in) {
    if (!state->inpainter) state->inpainter = MakeInpainter(kind, {});
    const size_t key = HashValues(in.depth->data(), in.depth->values().size()) ^
                       (HashValues(in.rgb->data(), in.rgb->values().size()) << 1);
    const double needed = std::max(0.5, std::abs(in.shift_m));
    if (!state->ldi || state->key != key || needed > state->max_shift_m) {
      LdiBuildOptions options;
      options.max_shift_m = needed;
      const LabelMap* labels = in.labels && !in.labels->empty() ? in.labels : nullptr;
      const ImageU16* instances = in.instances && !in.instances->empty() ? in.instances : nullptr;
      const ImageF* boundary = in.boundary && !in.boundary->empty() ? in.boundary : nullptr;
      state->ldi = BuildLdi({*in.rgb, ColorEncoding::kSrgb}, *in.depth, labels, instances,
                            *state->inpainter, options, nullptr, boundary);
      state->key = key;
      state->max_shift_m = needed;
    }
    LdiRenderOptions render;
    render.shift_m = in.shift_m;
    return RenderLdi(*state->ldi, render).color;
  };
}

using MethodFactory = std::function<ViewSynthesisMethod()>;

const std::map<std::string, MethodFactory>& Registry() {
  static const std::map<std::string, MethodFactory> registry = {
      // The unadapted capture: what viewers see today.
      {"identity",
       [] { return ViewSynthesisMethod([](const MethodInput& in) { return *in.rgb; }); }},
      // The paper's baseline: parallax mapping + interpolation of the disoccluded holes.
      {"parallax",
       [] {
         return ViewSynthesisMethod([](const MethodInput& in) {
           ParallaxOptions options;
           options.shift_m = in.shift_m;
           return RenderParallax(*in.rgb, *in.depth, options).color;
         });
       }},
      // The paper's method: LDI with learned inpainting, and with the two other inpainters.
      {"ldi", [] { return LdiMethod(InpainterKind::kLearned); }},
      {"ldi-exemplar", [] { return LdiMethod(InpainterKind::kExemplar); }},
      {"ldi-diffusion", [] { return LdiMethod(InpainterKind::kDiffusion); }},
  };
  return registry;
}

}  // namespace

ViewSynthesisMethod FindMethod(const std::string& name) {
  const auto& registry = Registry();
  const auto it = registry.find(name);
  if (it != registry.end()) return it->second();
  std::string known;
  for (const auto& [key, method] : registry) known += (known.empty() ? "" : ", ") + key;
  throw Error("unknown method '" + name + "' (available: " + known + ")");
}

std::vector<std::string> MethodNames() {
  std::vector<std::string> names;
  for (const auto& [key, method] : Registry()) names.push_back(key);
  return names;
}

}  // namespace eyelevel
