// Building the omnidirectional LDI from a panorama and its depth (paper Sec. 4.2, after Shih et
// al. 2020): find the semantic-guided depth edges, start from one fully connected layer, cut the
// links across the edges, and, for each edge in order of decreasing parallax, build the
// synthesis region (the background hidden behind the foreground side of the edge, as wide as the
// largest eye shift asked for can reveal) and its context (the background side), inpaint depth
// then colour in an undistorted perspective view centred on the region, and add the new samples
// as a layer linked to the context.
#pragma once

#include <cstddef>

#include "eyelevel/image/image.h"
#include "eyelevel/inpaint/inpainter.h"
#include "eyelevel/ldi/discontinuities.h"
#include "eyelevel/ldi/ldi.h"

namespace eyelevel {

struct LdiBuildOptions {
  DiscontinuityOptions discontinuities;  // Edge detection (see discontinuities.h).
  // The largest |dy| (metres) the LDI must support: it sets how far behind each edge the
  // background is synthesized (the edge's angular parallax at this shift).
  double max_shift_m = 0.5;
  double synthesis_margin = 1.25;  // The synthesis width is this factor times the parallax ...
  int synthesis_pad_px = 3;        // ... plus these pixels.
  int max_synthesis_px = 0;        // Cap on the synthesis width; 0 = H / 8.
  double context_deg = 6.0;        // Context margin around a region in its local view (degrees).
  int max_view_px = 256;           // Largest local view side (pixels; multiple of 32, >= 64).
  // Context pixels this close (local-view pixels) to the foreground or the hole are not used,
  // since their captured colour mixes both sides of the edge. Off by default: on the synthetic
  // bench, whose views are anti-aliased like the capture, 2 px cost 0.6 dB on the disoccluded
  // pixels.
  int context_erosion_px = 0;
  // Separate the anti-aliased foreground/background mix at vertical cuts into a matte (drawn by
  // the renderer as the foreground's one-pixel fringe) and an un-mixed background colour. Off by
  // default: on the synthetic bench it cost 0.7 dB on the disoccluded pixels at +0.25 m.
  bool unmix_edges = false;

  // Throws Error on out-of-range values.
  void Check() const;
};

// What BuildLdi did, for logs and reports.
struct LdiBuildStats {
  int edges = 0;                 // Depth edges kept after linking and the length rule.
  int regions = 0;               // Local views inpainted.
  size_t inpainted_samples = 0;  // Samples added behind the edges.
  double discontinuity_ms = 0.0, regions_ms = 0.0, inpaint_depth_ms = 0.0, inpaint_color_ms = 0.0,
         merge_ms = 0.0;
};

// Builds the LDI of `color` (3 channels) with radial `depth` (metres, NaN / inf = sky).
// `labels`, `instances` and `boundary` (the depth network's occlusion-boundary probabilities,
// see FindDiscontinuities) guide the edge test and may be null. Deterministic for a
// deterministic inpainter.
Ldi BuildLdi(const ColorImage& color, const DepthMap& depth, const LabelMap* labels,
             const ImageU16* instances, const Inpainter& inpainter, const LdiBuildOptions& options,
             LdiBuildStats* stats = nullptr, const ImageF* boundary = nullptr);

}  // namespace eyelevel
