// View-synthesis methods that `eyelevel eval` compares, behind one interface, so later methods
// (the layered depth image, network depth) register here without touching the harness.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "eyelevel/image/image.h"

namespace eyelevel {

// What a method gets: the capture view and the eye shift to render.
struct MethodInput {
  const ImageF* rgb = nullptr;          // Capture panorama, sRGB [0, 1].
  const DepthMap* depth = nullptr;      // Radial depth of the capture (ground truth or estimated).
  const LabelMap* labels = nullptr;     // Semantic labels, when the depth source provides them.
  const ImageU16* instances = nullptr;  // Object instance ids, when known (synthetic data).
  const ImageF* boundary = nullptr;     // Occlusion-boundary probabilities (network v2), or none.
  double shift_m = 0.0;                 // dy, positive = up.
};

// Renders the panorama seen from the shifted eye, same size as the input.
using ViewSynthesisMethod = std::function<ImageF(const MethodInput&)>;

// A new instance of the method registered under `name` ("identity", "parallax", "ldi" (learned
// inpainting), "ldi-exemplar", "ldi-diffusion"); throws Error listing the known names otherwise.
// An instance may cache per-capture work (the LDI method builds each capture's LDI once for all
// its shifts), so use one instance per thread.
ViewSynthesisMethod FindMethod(const std::string& name);

// Names of all registered methods.
std::vector<std::string> MethodNames();

}  // namespace eyelevel
