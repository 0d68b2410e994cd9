// Pictures of the pipeline's intermediate maps, for people to look at: colourised depth,
// semantic labels, probabilities and masks, and a contact sheet that tiles them. Every function
// returns an sRGB image (3 channels, values in [0, 1]) ready for WriteColor.
#pragma once

#include <array>
#include <vector>

#include "eyelevel/image/image.h"

namespace eyelevel {

// An sRGB colour, each channel in [0, 1].
using Rgb = std::array<float, 3>;

// Colour of near-to-far position t in [0, 1] (clamped): warm for near (t = 0), through yellow
// and green, to cool blue for far (t = 1). Perceptually ordered and readable in grey.
Rgb DepthRamp(double t);

// Colourises radial depth by inverse depth (disparity), so that near structure gets most of the
// range: the 2nd and 98th percentiles of the finite positive depths map to the two ends of
// DepthRamp. Sky (+inf) is drawn black, invalid pixels (NaN, <= 0) dark grey. A map with no
// finite depth is all black and grey. One-channel input only (EL_CHECK).
ImageF ColorizeDepth(const DepthMap& depth);

// The fixed colour of each DESIGN.md semantic class id; ids >= kNumSemanticClasses are magenta.
Rgb LabelColor(uint8_t label);

// Colourises a label map with LabelColor.
ImageF ColorizeLabels(const LabelMap& labels);

// A one-channel map of values in [0, 1] (clamped; NaN = 0) as grey.
ImageF GreyImage(const ImageF& values);

// `base` (sRGB, 3 channels) dimmed to `dim` of its brightness (1 = unchanged), with every pixel
// where `mask` is non-zero painted `color`. `mask` must have base's size (EL_CHECK).
ImageF PaintMask(const ImageF& base, const ImageU8& mask, const Rgb& color, float dim = 1.0f);

// `mask` with every pixel within `radius` (Chebyshev distance, columns wrapping as on the sphere)
// of a non-zero pixel set to 255, so that thin lines survive being shrunk into a tile.
// radius 0 returns a copy. Throws Error for a negative radius.
ImageU8 DilateMask(const ImageU8& mask, int radius);

// Lays `tiles` (3-channel sRGB images of any size) out row-major, `columns` per row, each
// area-resampled to tile_width x tile_height, with a 4-pixel dark-grey gutter between tiles and
// around the sheet; an empty tile leaves its slot grey. Throws Error for no tiles or a non-positive
// size or column count.
ImageF ContactSheet(const std::vector<ImageF>& tiles, int columns, int tile_width, int tile_height);

// Width of the gutter ContactSheet draws, in pixels.
inline constexpr int kSheetGutterPx = 4;

}  // namespace eyelevel
