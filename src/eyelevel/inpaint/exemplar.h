// Exemplar inpainter: PatchMatch-style patch synthesis (Barnes et al. 2009) whose source patches
// are restricted to the context (background side of the edge), so real textures the networks
// never saw are continued; depth is filled by smooth diffusion of the context's disparity.
#pragma once

#include <memory>

#include "eyelevel/inpaint/inpainter.h"

namespace eyelevel {

std::unique_ptr<Inpainter> MakeExemplarInpainter(const InpainterOptions& options);

}  // namespace eyelevel
