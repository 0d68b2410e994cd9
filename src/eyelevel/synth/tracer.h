// Embree 3 ray tracer for the synthetic scenes: equirect panoramas with anti-aliased colour,
// radial depth, semantic labels and instance ids from the pixel-centre rays, and the
// disocclusion mask between two eye positions. Rays go in 16-wide packets over 4 x 4 pixel
// tiles (NOTES.md: 10.6 ms of primary rays per 1024 x 512 panorama on these 2 cores).
#pragma once

#include <memory>

#include <Eigen/Core>

#include "eyelevel/image/image.h"
#include "eyelevel/synth/scene.h"
#include "eyelevel/synth/textures.h"

namespace eyelevel {

struct TraceOptions {
  int width = 1024;  // Panorama size (2:1).
  int height = 512;
  int aa_samples = 4;     // Stratified colour samples per pixel (1, 4, 9 or 16).
  int ao_rays = 1;        // Ambient-occlusion rays per colour sample.
  float exposure = 1.0f;  // Linear scale before the sRGB encoding.

  void Check() const;
};

// One rendered view. Depth, labels and instances come from the ray through the pixel centre.
struct TracedView {
  ImageF rgb;          // sRGB in [0, 1], 3 channels.
  DepthMap depth;      // Radial metres; +inf for sky.
  LabelMap labels;     // DESIGN.md classes; sky = 4.
  ImageU16 instances;  // Object instance ids; 0 for sky.
};

class SceneTracer {
 public:
  // Builds the BVH of `scene`. Both arguments must outlive the tracer. Throws Error when Embree
  // cannot start.
  SceneTracer(const SynthScene& scene, const TextureLibrary& textures);
  ~SceneTracer();
  SceneTracer(const SceneTracer&) = delete;
  SceneTracer& operator=(const SceneTracer&) = delete;

  // Renders the panorama seen from world point `eye`. Thread-parallel; deterministic.
  TracedView Render(const Eigen::Vector3d& eye, const TraceOptions& options) const;

  // For the view from `eye` with radial `depth`, marks (1) the pixels whose surface point is not
  // visible from `capture_eye`: the disoccluded pixels, which no single-view method can know.
  // A sky pixel is disoccluded when an object blocks its direction from `capture_eye` (sky
  // revealed behind a foreground edge).
  ImageU8 Disocclusion(const Eigen::Vector3d& eye, const DepthMap& depth,
                       const Eigen::Vector3d& capture_eye) const;

  // Distance along one ray to the nearest surface, or +inf (for tests).
  float TraceDistance(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir) const;

 private:
  friend class PathTracer;
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace eyelevel
