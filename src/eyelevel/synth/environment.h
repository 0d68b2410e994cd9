// An environment light from an equirect HDRI (the CC0 world maps that the Debian package
// blender-data installs under datafiles/studiolights/world/): radiance lookup in any direction and
// importance sampling proportional to luminance (piecewise-constant 2D distribution over the
// pixels, with the sin(latitude) Jacobian), as a path tracer needs for next-event estimation.
// Directions are in the world frame of DESIGN.md (+Y up, -Z forward = longitude 0, +X right =
// longitude +90 degrees); pixel (x, y) of the map covers longitude
// [-180 + 360 x / W, -180 + 360 (x + 1) / W] degrees and latitude [90 - 180 y / H, ...].
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "eyelevel/image/image.h"

namespace eyelevel {

class EnvironmentMap {
 public:
  // A uniform environment of `radiance` (linear RGB) in every direction.
  explicit EnvironmentMap(const Eigen::Vector3f& radiance = Eigen::Vector3f::Zero());

  // From a linear-RGB float image (3 channels, any W x H with W = 2 H), scaled by `scale` and
  // turned by `yaw_rad` about +Y (a direction at longitude lon looks up the map at lon - yaw).
  EnvironmentMap(const ImageF& linear_rgb, float scale, double yaw_rad, std::string name);

  // Reads an HDRI (EXR or Radiance HDR, through image/io's ReadColor; kept in float), downsampled
  // by area averaging to at most `max_width` pixels wide. Throws Error naming the file when it
  // cannot be read or is not 2:1.
  static EnvironmentMap Load(const std::filesystem::path& path, float scale, double yaw_rad,
                             int max_width = 512);

  // Reads an HDRI as linear RGB (EXR or Radiance HDR through image/io's ReadColor), checks that it
  // is a 2:1 RGB image and downsamples it by area averaging to at most `max_width` pixels wide.
  // Throws Error naming the file.
  static ImageF ReadImage(const std::filesystem::path& path, int max_width = 512);

  // The world HDRIs of blender-data (sorted by name); empty when the package is missing.
  static std::vector<std::filesystem::path> DefaultFiles();

  const std::string& name() const { return name_; }

  // Radiance arriving from direction `dir` (unit), nearest pixel.
  Eigen::Vector3f Radiance(const Eigen::Vector3f& dir) const;

  // Draws a direction with probability density Pdf(dir) (per steradian) from two uniform numbers
  // in [0, 1); returns the unit direction and sets *pdf.
  Eigen::Vector3f Sample(float u1, float u2, float* pdf) const;

  // Density of Sample() at `dir` (per steradian).
  float Pdf(const Eigen::Vector3f& dir) const;

  // Mean radiance over the sphere (solid-angle weighted).
  Eigen::Vector3f Mean() const;

 private:
  int Pixel(const Eigen::Vector3f& dir, int* x, int* y) const;

  std::string name_;
  ImageF map_;  // Linear RGB, scaled.
  double yaw_rad_ = 0.0;
  std::vector<float> row_cdf_;      // H + 1 entries: marginal over rows.
  std::vector<float> col_cdf_;      // H x (W + 1): conditional over columns of each row.
  std::vector<float> pixel_pdf_;    // H x W: probability of each pixel (sums to 1).
  std::vector<float> row_sin_;      // H + 1 entries: sin(latitude) at the row borders, top first.
  std::vector<float> row_density_;  // H: 1 / solid angle of one pixel of each row.
};

}  // namespace eyelevel
