// The fast fallback inpainter: OpenCV's Telea fast-marching diffusion for colour, and the same
// diffusion in disparity (1/depth) for depth, using only context pixels.
// (OpenCV 4.6's cv::inpaint returns noise on float input and drifts on 8-bit input, so diffusion.cc
// implements the Telea-style first-order fast-marching fill itself, in float.)
#pragma once

#include <memory>

#include "eyelevel/inpaint/inpainter.h"

namespace eyelevel {

std::unique_ptr<Inpainter> MakeDiffusionInpainter(const InpainterOptions& options);

}  // namespace eyelevel
