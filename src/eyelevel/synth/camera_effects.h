// What a real consumer 360 camera does to a picture, applied to the rendered colour of a
// synthetic view so the depth network learns photographs rather than renders. Depth, labels and
// instances are never touched. Every effect is randomised per view by RandomCameraEffects and is
// deterministic in its parameters (same parameters, same image, same bytes).
//
// The camera model is a two-lens (back-to-back fisheye) camera: lens A looks along the view's
// -Z axis (the panorama centre, longitude 0), lens B along +Z (longitude +-180 degrees); the
// stitching seam is the great circle at 90 degrees from both axes (longitudes +-90 degrees), where
// each lens is at the edge of its field of view.
#pragma once

#include <cstdint>
#include <string>

#include "eyelevel/image/image.h"
#include "eyelevel/synth/random.h"

namespace eyelevel {

struct CameraEffects {
  // Sensor noise, in linear light: Poisson-like shot noise of variance shot * v plus Gaussian read
  // noise of standard deviation read, per channel; three quarters of the variance is common to the
  // channels (luma), a quarter is per channel (chroma). Independent from pixel to pixel.
  float shot_noise = 0.0f;  // Typical 0..0.004.
  float read_noise = 0.0f;  // Typical 0..0.004.
  // Vignetting of each lens: linear light scaled by 1 - vignetting * (theta / 90 deg)^4, theta the
  // angle from that lens axis.
  float vignetting = 0.0f;  // 0..0.5.
  // Lateral chromatic aberration: red and blue sampled at theta * (1 +- aberration) around the lens
  // axis (red outward, blue inward).
  float aberration = 0.0f;  // 0..0.006.
  // Stitching seam: a band `seam_width_deg` wide around longitudes +-90 deg, blurred (Gaussian of
  // sigma seam_blur_px pixels, blended in with a weight falling smoothly from 1 on the seam to 0 at
  // the band's edge), with lens B's side shifted by (seam_shift_x_px, seam_shift_y_px) pixels at
  // the seam, and a brightness step of seam_gain between the two lenses.
  // The band is measured as the angle from that great circle, so it widens in longitude towards
  // the poles, which the circle passes through. The shift fades out over 20 deg on lens B's side;
  // the gain is blended over the band (at least +-1 deg). Pixel amounts are in pixels of the image
  // they are applied to (not scaled with its size).
  float seam_width_deg = 0.0f;   // 0..8 (full width; 0 = no blur).
  float seam_blur_px = 0.0f;     // 0..3.
  float seam_shift_x_px = 0.0f;  // -2..2, + = lens B's content moves right.
  float seam_shift_y_px = 0.0f;  // -2..2, + = lens B's content moves down.
  float seam_gain = 1.0f;        // 0.95..1.05 applied to lens B's hemisphere in linear light.
  // Tripod at the nadir: a disc of angular radius tripod_radius_deg around straight down, either a
  // dark blurred blob (mode 1: a tripod in the scene, soft edge over the outer 20% of the radius,
  // three legs reaching out further than the rest) or a flat logo patch (mode 2: a grey disc with
  // a lighter ring at 70% of the radius, pasted over the stitched image), 0 = none.
  int tripod_mode = 0;
  float tripod_radius_deg = 0.0f;  // 8..25.
  float tripod_grey = 0.1f;        // Linear grey level of the blob or patch, typical 0.02..0.15.
  // JPEG compression (OpenCV imencode / imdecode) at this quality; 0 = none (lossless output).
  int jpeg_quality = 0;  // 55..95.
  uint64_t seed = 0;     // Of the noise (and of the directions of the tripod's legs).

  // One line for meta.json / logs, e.g. "noise 0.002/0.001 vignette 0.31 ...".
  std::string Describe() const;
};

// Plausible random effects, each present with its own probability (noise 0.8, vignetting 0.7,
// aberration 0.6, seam 0.6, tripod 0.5 split evenly between blob and patch, JPEG 0.7), amounts
// uniform in the typical ranges above. Every value is drawn whether its effect is kept or not, so
// the number of draws is fixed; deterministic in rng.
CameraEffects RandomCameraEffects(Rng& rng);

// Applies `effects` in camera order (scene: tripod blob; optics: aberration, vignetting; sensor:
// noise; stitching: seam; logo patch; encoder: JPEG) to `rgb`, an sRGB image in [0, 1] with 3
// channels and 2:1 aspect (equirect), working in linear light. Returns the new image, clamped to
// [0, 1] (a copy of `rgb` when no effect is present); `rgb` is left as it was. Throws Error for
// another image shape or a parameter out of its range: negative or non-finite amounts, noise,
// vignetting or tripod_grey above 1, aberration above 0.1, seam_width_deg or tripod_radius_deg
// above 90, seam_blur_px or |shift| above 100, seam_gain outside [0.5, 2], tripod_mode not 0, 1
// or 2, jpeg_quality not 0 or 1..100. Thread-safe; the result does not depend on the thread count.
ImageF ApplyCameraEffects(const ImageF& rgb, const CameraEffects& effects);

}  // namespace eyelevel
