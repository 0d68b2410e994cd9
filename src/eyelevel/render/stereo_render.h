// Omnidirectional stereo (ODS) panoramas rendered from an LDI at a new eye height: one
// equirect panorama per eye, for the top-bottom and side-by-side stereo 360 files that ordinary
// players show in a headset.
//
// The ODS camera model: for output column longitude theta, both eyes lie on the horizontal
// viewing circle of radius r = IPD / 2 around the (shifted) eye centre, at +-r along the right
// vector of theta, and look along theta: the right eye's ray for pixel (theta, phi) starts at
// r * right(theta) and runs along the DESIGN.md direction of (theta, phi); the left eye's starts at
// -r * right(theta). A point at horizontal distance rho and longitude lambda is seen by the eye
// of sign s (+1 right, -1 left) at theta = lambda - asin(s r / rho), so the two eyes' images of a
// point at distance d ahead are 2 asin(r / d) apart.
//
// Near the poles ODS would tear (every column's eye is somewhere else on the circle while all
// columns meet at the pole), so the radius fades with latitude (pole merging): r(phi) = r for
// |phi| <= merge_start_deg, smoothstep down to 0 at merge_end_deg, and 0 beyond, where both eyes
// see exactly the mono panorama of RenderLdi.
//
// Rendering: every linked pixel quad of the LDI (the same connectivity as the glTF mesh,
// export/ldi_mesh.h) is projected with that model into each eye's equirect image and rasterized
// with a z-buffer on the distance along the ray; colours are interpolated linearly in the image.
// Sky (+inf depth) lies behind every surface and does not move. Pixels beyond merge_end_deg
// are the mono render's; pixels no triangle covers are filled by interpolation.
#pragma once

#include <array>
#include <string>

#include <Eigen/Core>

#include "eyelevel/image/image.h"
#include "eyelevel/ldi/ldi.h"
#include "eyelevel/render/ldi_render.h"

namespace eyelevel {

// The default interpupillary distance, metres: the adult median.
inline constexpr double kDefaultIpdM = 0.064;

struct StereoRenderOptions {
  double shift_m = 0.0;         // Vertical eye shift dy in metres; positive = the eye moves up.
  double ipd_m = kDefaultIpdM;  // Interpupillary distance: twice the viewing circle's radius.
  // Pole merging: the full eye separation up to this latitude (degrees)...
  double merge_start_deg = 60.0;
  // ...and none from this latitude on (degrees, > merge_start_deg, <= 90).
  double merge_end_deg = 80.0;
  double fringe_alpha = 0.5;  // Of the mono render beyond merge_end_deg (LdiRenderOptions).
  bool fill_holes = true;     // Fill pixels no triangle covers by interpolation.

  // Throws Error on out-of-range values.
  void Check() const;
};

// The viewing circle's radius at latitude `lat_rad` (metres), with pole merging.
double OdsEyeRadius(const StereoRenderOptions& options, double lat_rad);

// Where an ODS eye sees a point `p` (metres, in the frame of the shifted eye centre, DESIGN.md
// axes): its longitude and latitude (radians) and the distance along that eye's ray. `valid` is
// false for a point inside the viewing circle, which no ODS ray reaches.
struct OdsProjection {
  double lon = 0.0;
  double lat = 0.0;
  double distance = 0.0;
  bool valid = false;
};
enum class Eye { kLeft = 0, kRight = 1 };
OdsProjection ProjectOds(const Eigen::Vector3d& p, Eye eye, const StereoRenderOptions& options);

struct StereoRenderResult {
  std::array<ImageF, 2> color;       // Per Eye: the panorama (LDI size and encoding).
  std::array<DepthMap, 2> depth;     // Per Eye: distance along the eye's ray (+inf for sky).
  std::array<ImageU8, 2> hole_mask;  // Per Eye: 1 where nothing covered the pixel.
  LdiRenderResult mono;              // The mono render at the same shift (used at the poles).
};

// Renders both eyes of `ldi` seen from the eye centre moved by options.shift_m.
// Thread-parallel; deterministic.
StereoRenderResult RenderLdiStereo(const Ldi& ldi, const StereoRenderOptions& options);

// How the two eyes share one file: top-bottom (left eye on top, W x 2H) or side-by-side (left
// eye on the left, 2W x H), the layouts of YouTube, Meta Quest and most 360 players; or a Google
// VR photo JPEG (depth/vr_photo.h: the left eye's equirect with the right eye in its XMP), whose
// images are packed top-bottom until the file is written.
enum class StereoLayout { kTopBottom, kSideBySide, kVrPhoto };

// Parses "top-bottom", "side-by-side" or "vr-photo" (throws Error listing the valid names
// otherwise).
StereoLayout ParseStereoLayout(const std::string& name);
const char* StereoLayoutName(StereoLayout layout);

// Packs two images of equal size into one in `layout` (kVrPhoto: top-bottom).
template <typename T>
Image<T> PackStereo(const Image<T>& left, const Image<T>& right, StereoLayout layout);

}  // namespace eyelevel
