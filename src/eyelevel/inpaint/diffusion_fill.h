// Internal to the inpaint module: the diffusion fills shared by the diffusion inpainter and the
// exemplar inpainter (its depth, and its colour fallback). Defined in diffusion.cc.
#pragma once

#include <span>

#include "eyelevel/inpaint/inpainter.h"

namespace eyelevel::internal {

// Depth written where a region has no usable context pixel at all (metres).
inline constexpr float kFallbackFillDepthM = 100.0f;
// Colour written where a region has no usable context pixel at all (sRGB, each channel).
inline constexpr float kFallbackFillColor = 0.5f;
// The farthest depth a fill writes (metres): keeps fills behind a sky context finite.
inline constexpr float kMaxFillDepthM = 1000.0f;

// Fills region.depth at the hole pixels by a first-order (Telea-style) fast-marching fill of the
// context's disparity (1 / depth), so planar backgrounds continue; only context pixels and hole
// pixels filled before contribute.
// Context pixels with NaN depth are ignored, +inf (sky) counts as disparity 0. The result is
// finite and > 0, clamped to [1/2, 2] times the context's disparity range. Without any usable
// context pixel the hole gets kFallbackFillDepthM (logged at debug level).
void FillHoleDepthByDiffusion(InpaintRegion& region);

// Fills region.color at the hole pixels by the same fast-marching fill, zeroth order (radius 5 px,
// float) of the context colours, clamped to [0, 1]; only context pixels and hole pixels filled
// before contribute. Without any context pixel the hole gets kFallbackFillColor grey (logged at
// debug level).
void FillHoleColorByDiffusion(InpaintRegion& region);

// Checks every region, then runs FillHoleDepthByDiffusion on them in parallel: the depth pass of
// both the diffusion and the exemplar inpainter.
void FillHolesDepthByDiffusion(std::span<InpaintRegion> regions);

}  // namespace eyelevel::internal
