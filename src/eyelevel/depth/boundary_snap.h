// Turns the depth network's blurred depth edges into steps, where its occlusion-boundary head
// says there is an occlusion edge, and puts each step on the image's edge.
//
// A regression network trained with per-pixel losses predicts a ramp of two or three of its
// pixels across an occlusion edge (the mean of both sides where it is unsure). Neither the
// guided upsampling (image/guided_upsample.h, which switches surfaces only where low-resolution
// neighbours jump) nor the LDI's edge test (ldi/discontinuities.h, a jump between neighbours) can
// use a ramp. At the network's resolution, for every pixel of the boundary band (boundary
// probability >= threshold) whose depth varies:
//   1. walk along the log-depth gradient in both directions until the band ends (at most
//      max_reach_px) to the two sides' depths, d_a (behind the pixel) and d_b (ahead);
//   2. if they differ by less than a discontinuity (relative disparity jump), leave the pixel;
//   3. otherwise find the largest colour step along the walk: if it is large enough
//      (min_color_step), the pixel takes the depth of the side of that step it lies on (so the
//      depth step lands on the colour edge); if not, the side whose log depth is nearer its own.
// Pixels outside the band, sky (+inf) and invalid (NaN) pixels and ramps towards sky are left
// as they are. Equirect conventions: columns wrap across the seam, rows clamp at the poles.
#pragma once

#include "eyelevel/image/image.h"

namespace eyelevel {

struct BoundarySnapOptions {
  double threshold = 0.5;           // Boundary probability of the band.
  int max_reach_px = 4;             // Longest walk out of the band, in pixels.
  double min_disparity_jump = 0.1;  // As DiscontinuityOptions::min_disparity_jump.
  double min_color_step = 0.06;     // Euclidean sRGB step (0-1) that counts as the colour edge.

  // Throws Error naming the offending field when a value is out of range.
  void Check() const;
};

struct BoundarySnapStats {
  int band_pixels = 0;     // Pixels at or above the threshold.
  int snapped_pixels = 0;  // Of them, pixels given one side's depth.
  int color_decided = 0;   // Of those, pixels placed by the colour edge (else by depth).
};

// Snaps `depth` (one channel, radial) at the band of `boundary` (probabilities, same size) using
// the colours of `srgb` (3 channels in [0, 1], same size). Throws Error on mismatched sizes or bad
// options. Deterministic.
DepthMap SnapDepthToBoundaries(const DepthMap& depth, const ImageF& boundary, const ImageF& srgb,
                               const BoundarySnapOptions& options = {},
                               BoundarySnapStats* stats = nullptr);

}  // namespace eyelevel
