#include "eyelevel/geometry/perspective.h"

#include <cmath>
#include <cstdio>
#include <sstream>
#include <vector>

#include <Eigen/Geometry>

#include "eyelevel/geometry/sphere.h"
#include "eyelevel/util/error.h"
#include "eyelevel/util/limits.h"

namespace eyelevel {

void PerspectiveCamera::Check() const {
  if (!(hfov_deg > 0.0 && hfov_deg < 180.0)) {
    throw Error("perspective view: hfov must be in (0, 180) degrees, got " +
                std::to_string(hfov_deg));
  }
  if (width <= 0 || height <= 0 || width > 16384 || height > 16384) {
    throw Error("perspective view: size must be between 1x1 and 16384x16384, got " +
                std::to_string(width) + "x" + std::to_string(height));
  }
  CheckImageSize(width, height, "perspective view");
  if (!(pitch_deg >= -90.0 && pitch_deg <= 90.0)) {
    throw Error("perspective view: pitch must be in [-90, 90] degrees, got " +
                std::to_string(pitch_deg));
  }
  if (!(yaw_deg >= -360.0 && yaw_deg <= 360.0)) {
    throw Error("perspective view: yaw must be in [-360, 360] degrees, got " +
                std::to_string(yaw_deg));
  }
}

double PerspectiveCamera::FocalPx() const {
  return 0.5 * width / std::tan(0.5 * DegToRad(hfov_deg));
}

Eigen::Matrix3d PerspectiveCamera::WorldFromCamera() const {
  // Yaw turns -Z toward +X, i.e. a rotation by -yaw about +Y; pitch turns -Z toward +Y.
  const Eigen::Matrix3d yaw =
      Eigen::AngleAxisd(-DegToRad(yaw_deg), Eigen::Vector3d::UnitY()).toRotationMatrix();
  const Eigen::Matrix3d pitch =
      Eigen::AngleAxisd(DegToRad(pitch_deg), Eigen::Vector3d::UnitX()).toRotationMatrix();
  return yaw * pitch;
}

Eigen::Vector3d PerspectiveCamera::PixelToDirection(double x, double y) const {
  const double f = FocalPx();
  const Eigen::Vector3d dir_in_cam((x + 0.5 - 0.5 * width) / f, -(y + 0.5 - 0.5 * height) / f,
                                   -1.0);
  return (WorldFromCamera() * dir_in_cam).normalized();
}

std::optional<Eigen::Vector2d> PerspectiveCamera::DirectionToPixel(
    const Eigen::Vector3d& dir_in_world) const {
  const Eigen::Vector3d d = WorldFromCamera().transpose() * dir_in_world;
  if (d.z() >= -1e-12) return std::nullopt;
  const double f = FocalPx();
  const double x = d.x() / -d.z() * f + 0.5 * width - 0.5;
  const double y = -d.y() / -d.z() * f + 0.5 * height - 0.5;
  return Eigen::Vector2d(x, y);
}

PerspectiveCamera PerspectiveCamera::Parse(const std::string& text) {
  std::vector<std::string> parts;
  std::stringstream stream(text);
  for (std::string part; std::getline(stream, part, ',');) parts.push_back(part);
  if (!text.empty() && text.back() == ',') parts.emplace_back();  // getline drops a last "".
  const std::string expected = " (expected yaw,pitch,hfov,WxH, e.g. 30,-10,90,1280x960)";
  if (parts.size() != 4) throw Error("perspective view '" + text + "': need 4 fields" + expected);
  PerspectiveCamera camera;
  try {
    size_t used = 0;
    camera.yaw_deg = std::stod(parts[0], &used);
    if (used != parts[0].size()) throw std::invalid_argument("yaw");
    camera.pitch_deg = std::stod(parts[1], &used);
    if (used != parts[1].size()) throw std::invalid_argument("pitch");
    camera.hfov_deg = std::stod(parts[2], &used);
    if (used != parts[2].size()) throw std::invalid_argument("hfov");
  } catch (const std::logic_error&) {
    throw Error("perspective view '" + text + "': yaw, pitch and hfov must be numbers" + expected);
  }
  int w = 0, h = 0;
  char x = 0, tail = 0;
  if (std::sscanf(parts[3].c_str(), "%d%c%d%c", &w, &x, &h, &tail) != 3 || (x != 'x' && x != 'X')) {
    throw Error("perspective view '" + text + "': size must be WxH" + expected);
  }
  camera.width = w;
  camera.height = h;
  camera.Check();
  return camera;
}

std::string PerspectiveCamera::Tag() const {
  char buffer[96];
  std::snprintf(buffer, sizeof(buffer), "yaw%g_pitch%g_hfov%g", yaw_deg, pitch_deg, hfov_deg);
  return buffer;
}

}  // namespace eyelevel
