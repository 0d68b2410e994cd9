// Learned inpainter: partial-convolution U-Nets (Liu et al. 2018) for depth and for colour,
// trained here on the synthetic data (`eyelevel train inpaint-depth|inpaint-color`), loaded
// from models/. No LibTorch types in this header.
#pragma once

#include <filesystem>
#include <memory>

#include "eyelevel/inpaint/inpainter.h"

namespace eyelevel {

std::unique_ptr<Inpainter> MakeLearnedInpainter(const InpainterOptions& options);

// The folder the learned weights are loaded from for `options` (see InpainterOptions).
std::filesystem::path ResolveModelsDir(const InpainterOptions& options);

}  // namespace eyelevel
