// Resampling between panorama projections: bilinear, with longitude wrap-around and correct
// neighbourhoods at the poles (a step over the pole continues on the opposite meridian).
#pragma once

#include <optional>

#include "eyelevel/geometry/cubemap.h"
#include "eyelevel/geometry/perspective.h"
#include "eyelevel/image/image.h"

namespace eyelevel {

// Bilinear sample of an equirect image at pixel-index coordinates (x, y) (integers at pixel
// centres). Columns wrap; rows beyond the top/bottom continue over the pole on the column half a
// turn away. Writes image.channels() values to `out`.
void SampleEquirectBilinear(const ImageF& image, double x, double y, float* out);

// Nearest-pixel sample with the same wrap rules.
void SampleEquirectNearest(const ImageF& image, double x, double y, float* out);
uint8_t SampleEquirectNearest(const ImageU8& image, double x, double y);  // One channel.

// Depth sample that never invents a depth across a discontinuity: bilinear (in double, so four
// equal depths give exactly that depth) when the four taps are finite and agree to within
// `max_relative_jump`, else the nearest tap. Same wrap rules.
float SampleEquirectDepth(const DepthMap& depth, double x, double y, double max_relative_jump);

// Equirect -> cubemap with faces of `face_size` pixels: the c3x2 layout (3N x 2N) when `face`
// is nullopt, else that one N x N face. Colour is bilinear (as ffmpeg's v360 with interp=linear).
ImageF EquirectToCubemap(const ImageF& equirect, int face_size,
                         std::optional<CubeFace> face = std::nullopt);

// The same for a depth map, with SampleEquirectDepth's sampling (no depth invented across a
// discontinuity), and for a one-channel label or mask image (nearest pixel).
DepthMap EquirectDepthToCubemap(const DepthMap& depth, int face_size,
                                std::optional<CubeFace> face = std::nullopt,
                                double max_relative_jump = 0.05);
ImageU8 EquirectLabelsToCubemap(const ImageU8& labels, int face_size,
                                std::optional<CubeFace> face = std::nullopt);

// Cubemap (c3x2, 3N x 2N) -> equirect of width x height; bilinear within faces, with samples
// near face borders taken from the neighbouring face through the shared direction.
ImageF CubemapToEquirect(const ImageF& cubemap, int width, int height);

// Equirect -> perspective view (bilinear).
ImageF EquirectToPerspective(const ImageF& equirect, const PerspectiveCamera& camera);

// Resizes an equirect image to width x height with area-correct filtering: box-filtered
// downsampling (by whole-pixel averaging in OpenCV's INTER_AREA sense) and bilinear upsampling,
// both wrapping in longitude.
ImageF ResizeEquirect(const ImageF& image, int width, int height);

// Resizes a depth map to width x height without inventing depths across discontinuities: each
// output pixel interpolates bilinearly when its four source neighbours agree to within
// `max_relative_jump` (and are all finite) and takes the nearest source value otherwise.
DepthMap ResizeDepth(const DepthMap& depth, int width, int height, double max_relative_jump = 0.05);

// Nearest-neighbour resize of a label or mask image.
ImageU8 ResizeNearest(const ImageU8& image, int width, int height);

}  // namespace eyelevel
