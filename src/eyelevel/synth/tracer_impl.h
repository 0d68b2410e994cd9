// Internal to synth/: the Embree state of a SceneTracer, shared with the path tracer
// (path_tracer.cc), which traces the same BVH.
#pragma once

#include <embree3/rtcore.h>

#include <algorithm>
#include <cmath>

#include <Eigen/Core>

#include "eyelevel/synth/scene.h"
#include "eyelevel/synth/textures.h"
#include "eyelevel/synth/tracer.h"

namespace eyelevel {

struct SceneTracer::Impl {
  const SynthScene& scene;
  const TextureLibrary& textures;
  RTCDevice device = nullptr;
  RTCScene rtc_scene = nullptr;

  Impl(const SynthScene& s, const TextureLibrary& t) : scene(s), textures(t) {}

  // Closest hits of up to 16 rays; invalid lanes are skipped.
  void Intersect(const int* valid, RTCRayHit16& rayhit) const {
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    for (int i = 0; i < 16; ++i) {
      rayhit.hit.geomID[i] = RTC_INVALID_GEOMETRY_ID;
      rayhit.hit.primID[i] = RTC_INVALID_GEOMETRY_ID;
    }
    rtcIntersect16(valid, rtc_scene, &context, &rayhit);
  }

  // Occlusion of up to 16 rays: on return, tfar = -inf where something was hit.
  void Occluded(const int* valid, RTCRay16& ray) const {
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    rtcOccluded16(valid, rtc_scene, &context, &ray);
  }

  Eigen::Vector3f Sky(const Eigen::Vector3f& dir) const {
    const SceneLighting& light = scene.lighting;
    if (!light.outdoor) return Eigen::Vector3f(0.02f, 0.02f, 0.02f);
    const float t = std::clamp(dir.y(), 0.0f, 1.0f);
    Eigen::Vector3f sky =
        (1.0f - std::sqrt(t)) * light.sky_horizon + std::sqrt(t) * light.sky_zenith;
    if (dir.y() < 0.0f) sky = light.sky_horizon * 0.6f;
    const float sun = dir.dot(light.sun_direction.cast<float>());
    if (sun > 0.9995f) sky += light.sun_color * 4.0f;
    return sky;
  }
};

}  // namespace eyelevel
