// The depth-edge map of a masked depth image: the edge input of the inpainting networks, computed
// the same way when training (nn/) and at inference (inpaint/).
#pragma once

#include "eyelevel/image/image.h"

namespace eyelevel {

// Marks context pixels next to a context neighbour (4-neighbourhood) whose depth differs by a
// ratio above `max_ratio` (the nearer of the two is marked). NaN depths never form an edge; +inf
// (sky) next to a finite depth marks the finite side. Throws Error when the images are not
// single-channel images of one size or when max_ratio < 1.
ImageU8 ContextDepthEdges(const DepthMap& depth, const ImageU8& context, double max_ratio = 1.08);

}  // namespace eyelevel
