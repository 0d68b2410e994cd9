// Path tracer of the photoreal generator (generator 3): unidirectional path tracing on the
// Embree BVH of a SceneTracer, with next-event estimation to the area lights of the scene
// (emissive triangles: lamps, ceiling panels), to its windows as portals onto the environment
// HDRI, and to the environment itself outdoors (importance-sampled, sun included); Lambertian
// surfaces with an optional glossy (Phong) or mirror lobe, thin glass that lets colour rays
// through; textures from the catalogue models. Then a film: exposure, white balance, a filmic tone
// curve and the sRGB encoding. Everything is deterministic in the options (counter-based random
// numbers per pixel and sample; the same bytes whatever the thread count).
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include <Eigen/Core>

#include "eyelevel/image/image.h"
#include "eyelevel/synth/random.h"
#include "eyelevel/synth/tracer.h"

namespace eyelevel {

struct PathTraceOptions {
  int width = 512;  // Panorama size (2:1).
  int height = 256;
  int samples = 8;  // Paths per pixel (jittered in the pixel).
  // Diffuse bounces after the first hit: light reaches the eye after at most bounces + 1
  // reflections (2: direct light plus two indirect bounces).
  int bounces = 2;
  // Next-event estimation (shadow rays to lights, portals and the environment at every vertex).
  // false = brute force: paths find lights only by hitting them (for tests; much noisier).
  bool next_event = true;
  // Largest luminance one sample of indirect light may add (fireflies from small bright lights
  // seen after a bounce; direct light is never clamped); 0 = none.
  float max_contribution = 3.0f;
  // Edge-aware denoising of the demodulated radiance (guided by albedo, depth and instances).
  bool denoise = true;
  uint32_t seed = 0;  // Decorrelates the noise of different scenes.

  void Check() const;
};

struct PathTracedView {
  ImageF radiance;     // Linear RGB (high dynamic range), 3 channels, averaged over the samples.
  ImageF albedo;       // Mean albedo of the first hits (3 channels; 0 for sky and lamps).
  DepthMap depth;      // Radial metres from the pixel-centre ray; +inf for sky.
  LabelMap labels;     // DESIGN.md classes; sky = 4.
  ImageU16 instances;  // Object instance ids; 0 for sky.
};

class PathTracer {
 public:
  // Traces the BVH of `tracer` (which must outlive this object) and collects the scene's lights.
  explicit PathTracer(const SceneTracer& tracer);
  ~PathTracer();
  PathTracer(const PathTracer&) = delete;
  PathTracer& operator=(const PathTracer&) = delete;

  // The panorama seen from world point `eye`. Thread-parallel; deterministic.
  PathTracedView Render(const Eigen::Vector3d& eye, const PathTraceOptions& options) const;

  // The radiance carried by one path from `origin` along unit `dir`; `pixel` and `sample` pick
  // its random numbers (for tests and benchmarks).
  Eigen::Vector3f TracePath(const Eigen::Vector3f& origin, const Eigen::Vector3f& dir,
                            uint32_t pixel, uint32_t sample, const PathTraceOptions& options) const;

  int num_emissive_triangles() const;
  int num_portal_triangles() const;

 private:
  struct Lights;
  const SceneTracer& tracer_;
  std::unique_ptr<Lights> lights_;
};

// The film of the virtual camera.
struct FilmOptions {
  // Exposure: the log-average luminance of the view is mapped to `key` (auto exposure, as a
  // camera meters), then scaled by 2^exposure_ev.
  float key = 0.18f;
  float exposure_ev = 0.0f;
  Eigen::Vector3f white_balance = Eigen::Vector3f::Ones();  // Per-channel gains (linear).
  // When > 0, the radiance scale to use instead of metering (the views of one scene share the
  // exposure of their capture view, as a camera on a tripod would).
  float fixed_scale = 0.0f;
};

// The radiance scale auto exposure picks for `radiance` (key and exposure_ev applied).
float ExposureScale(const ImageF& radiance, const FilmOptions& film);

// Random exposure offset (about +-1 EV) and white balance (a colour temperature error), as
// cameras leave them. Deterministic in rng.
FilmOptions RandomFilm(Rng& rng);

// Linear radiance to sRGB in [0, 1]: exposure, white balance, a filmic tone curve (a smooth toe
// and shoulder, highlights roll off rather than clip) and the sRGB encoding.
ImageF DevelopFilm(const ImageF& radiance, const FilmOptions& film);

}  // namespace eyelevel
