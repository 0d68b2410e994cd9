#include "eyelevel/synth/tracer.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <memory>
#include <string>

#include <Eigen/Geometry>

#include "eyelevel/geometry/sphere.h"
#include "eyelevel/image/io.h"
#include "eyelevel/synth/labels.h"
#include "eyelevel/synth/tracer_impl.h"
#include "eyelevel/util/threads.h"

namespace eyelevel {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr int kTile = 4;  // 4 x 4 pixels = one 16-wide packet.
constexpr uint8_t kSkyLabel = synth_labels::kSky;

// Deterministic hash of integers to [0, 1): the jitter and occlusion directions depend only on
// the pixel, the sample and the purpose, never on threads or call order.
float Hash01(uint32_t a, uint32_t b, uint32_t c) {
  uint32_t h = a * 0x8DA6B343u ^ b * 0xD8163841u ^ c * 0xCB1AB31Fu;
  h ^= h >> 16;
  h *= 0x7FEB352Du;
  h ^= h >> 15;
  h *= 0x846CA68Bu;
  h ^= h >> 16;
  return static_cast<float>(h >> 8) * (1.0f / 16777216.0f);
}

void ErrorCallback(void*, RTCError code, const char* message) {
  (void)code;
  (void)message;  // Reported through rtcGetDeviceError where it matters.
}

void InitRays(RTCRay16& ray) {
  for (int i = 0; i < 16; ++i) {
    ray.tnear[i] = 0.0f;
    ray.tfar[i] = kInf;
    ray.time[i] = 0.0f;
    ray.mask[i] = 0xFFFFFFFFu;
    ray.id[i] = static_cast<unsigned>(i);
    ray.flags[i] = 0;
  }
}

// LinearToSrgb through a table (4097 entries, linear interpolation: within 2e-5 of the exact
// curve above the first segment), to keep pow() out of the per-pixel loop.
class SrgbEncoder {
 public:
  SrgbEncoder() {
    for (int i = 0; i <= kSize; ++i) table_[i] = LinearToSrgb(static_cast<float>(i) / kSize);
  }
  float operator()(float v) const {
    const float f = v * kSize;
    const int i = std::min(kSize - 1, static_cast<int>(f));
    const float a = f - static_cast<float>(i);
    return table_[i] + a * (table_[i + 1] - table_[i]);
  }

 private:
  static constexpr int kSize = 4096;
  float table_[kSize + 1];
};

// Direction through pixel (x, y) offset by (jx, jy) pixels, from the table of pixel-centre sines
// and cosines and a small-angle rotation (no trigonometry per sample).
Eigen::Vector3f JitteredDirection(const EquirectRays& rays, int x, int y, float jx, float jy) {
  const float dlon = jx * static_cast<float>(kTwoPi / rays.width());
  const float dlat = -jy * static_cast<float>(kPi / rays.height());
  const float cdl = 1.0f - 0.5f * dlon * dlon, sdl = dlon * (1.0f - dlon * dlon / 6.0f);
  const float cda = 1.0f - 0.5f * dlat * dlat, sda = dlat * (1.0f - dlat * dlat / 6.0f);
  const float sin_lon =
      static_cast<float>(rays.sin_lon(x)) * cdl + static_cast<float>(rays.cos_lon(x)) * sdl;
  const float cos_lon =
      static_cast<float>(rays.cos_lon(x)) * cdl - static_cast<float>(rays.sin_lon(x)) * sdl;
  const float sin_lat =
      static_cast<float>(rays.sin_lat(y)) * cda + static_cast<float>(rays.cos_lat(y)) * sda;
  const float cos_lat =
      static_cast<float>(rays.cos_lat(y)) * cda - static_cast<float>(rays.sin_lat(y)) * sda;
  return Eigen::Vector3f(cos_lat * sin_lon, sin_lat, -cos_lat * cos_lon).normalized();
}

// The ray packets of one 4 x 4 tile, allocated once per tile (aligned operator new). Embree
// reads packets and their valid masks with aligned 64-byte vector loads, so both must be
// 64-byte aligned: an unaligned `int valid[16]` crashed inside rtcIntersect16 under ASan.
struct RayPackets {
  RTCRayHit16 centre;
  RTCRayHit16 primary;
  RTCRayHit16 ao;
  RTCRay16 shadow;
};

}  // namespace

void TraceOptions::Check() const {
  if (width <= 0 || height <= 0 || width != 2 * height) {
    throw Error("trace size must be 2:1, got " + std::to_string(width) + "x" +
                std::to_string(height));
  }
  const int n = static_cast<int>(std::lround(std::sqrt(aa_samples)));
  if (aa_samples < 1 || n * n != aa_samples) {
    throw Error("anti-aliasing samples must be a square number (1, 4, 9, 16)");
  }
  if (ao_rays < 0 || ao_rays > 64) throw Error("ambient-occlusion rays must be in 0..64");
}

SceneTracer::SceneTracer(const SynthScene& scene, const TextureLibrary& textures)
    : impl_(std::make_unique<Impl>(scene, textures)) {
  const std::string config = "threads=" + std::to_string(NumThreads());
  impl_->device = rtcNewDevice(config.c_str());
  if (!impl_->device) throw Error("cannot start Embree (rtcNewDevice failed)");
  rtcSetDeviceErrorFunction(impl_->device, ErrorCallback, nullptr);
  impl_->rtc_scene = rtcNewScene(impl_->device);
  RTCGeometry geometry = rtcNewGeometry(impl_->device, RTC_GEOMETRY_TYPE_TRIANGLE);
  const size_t num_vertices = scene.vertices().size() / 3;
  const size_t num_triangles = scene.num_triangles();
  if (num_triangles == 0) throw Error("scene '" + scene.family + "' has no geometry");
  auto* vertices = static_cast<float*>(rtcSetNewGeometryBuffer(
      geometry, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), num_vertices));
  auto* indices = static_cast<unsigned*>(rtcSetNewGeometryBuffer(
      geometry, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(unsigned), num_triangles));
  if (!vertices || !indices) throw Error("Embree could not allocate the scene buffers");
  std::memcpy(vertices, scene.vertices().data(), scene.vertices().size() * sizeof(float));
  std::memcpy(indices, scene.indices().data(), scene.indices().size() * sizeof(unsigned));
  rtcCommitGeometry(geometry);
  rtcAttachGeometry(impl_->rtc_scene, geometry);
  rtcReleaseGeometry(geometry);
  rtcSetSceneBuildQuality(impl_->rtc_scene, RTC_BUILD_QUALITY_HIGH);
  rtcCommitScene(impl_->rtc_scene);
  if (rtcGetDeviceError(impl_->device) != RTC_ERROR_NONE) {
    throw Error("Embree failed to build the scene BVH");
  }
}

SceneTracer::~SceneTracer() {
  if (impl_->rtc_scene) rtcReleaseScene(impl_->rtc_scene);
  if (impl_->device) rtcReleaseDevice(impl_->device);
}

float SceneTracer::TraceDistance(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir) const {
  const auto packet = std::make_unique<RTCRayHit16>();  // 64-byte aligned, see RayPackets.
  RTCRayHit16& rh = *packet;
  InitRays(rh.ray);
  alignas(64) int valid[16] = {-1};
  for (int i = 1; i < 16; ++i) valid[i] = 0;
  rh.ray.org_x[0] = static_cast<float>(origin.x());
  rh.ray.org_y[0] = static_cast<float>(origin.y());
  rh.ray.org_z[0] = static_cast<float>(origin.z());
  rh.ray.dir_x[0] = static_cast<float>(dir.x());
  rh.ray.dir_y[0] = static_cast<float>(dir.y());
  rh.ray.dir_z[0] = static_cast<float>(dir.z());
  impl_->Intersect(valid, rh);
  return rh.hit.geomID[0] == RTC_INVALID_GEOMETRY_ID ? kInf : rh.ray.tfar[0];
}

TracedView SceneTracer::Render(const Eigen::Vector3d& eye, const TraceOptions& options) const {
  options.Check();
  const int w = options.width, h = options.height;
  const int grid = static_cast<int>(std::lround(std::sqrt(options.aa_samples)));
  TracedView view;
  view.rgb = ImageF(w, h, 3);
  view.depth = DepthMap(w, h, 1, kInf);
  view.labels = LabelMap(w, h, 1, kSkyLabel);
  view.instances = ImageU16(w, h, 1, 0);
  const EquirectRays rays(w, h);
  const SynthScene& scene = impl_->scene;
  const SceneLighting& light = scene.lighting;
  const Eigen::Vector3f eye_f = eye.cast<float>();
  const int tiles_x = (w + kTile - 1) / kTile, tiles_y = (h + kTile - 1) / kTile;
  static const SrgbEncoder encode;

  ParallelFor(0, static_cast<int64_t>(tiles_x) * tiles_y, [&](int64_t tile) {
    const int tx = static_cast<int>(tile % tiles_x) * kTile;
    const int ty = static_cast<int>(tile / tiles_x) * kTile;
    int px[16], py[16];
    alignas(64) int valid[16];  // Embree loads valid masks with aligned vector loads.
    for (int i = 0; i < 16; ++i) {
      px[i] = tx + i % kTile;
      py[i] = ty + i / kTile;
      valid[i] = (px[i] < w && py[i] < h) ? -1 : 0;
    }
    auto set_origin = [&](RTCRay16& ray, int i, const Eigen::Vector3f& o) {
      ray.org_x[i] = o.x();
      ray.org_y[i] = o.y();
      ray.org_z[i] = o.z();
    };
    auto set_dir = [&](RTCRay16& ray, int i, const Eigen::Vector3f& d) {
      ray.dir_x[i] = d.x();
      ray.dir_y[i] = d.y();
      ray.dir_z[i] = d.z();
    };

    // Pixel-centre rays: depth, labels and instances.
    const auto packets = std::make_unique<RayPackets>();
    RTCRayHit16& centre = packets->centre;
    InitRays(centre.ray);
    for (int i = 0; i < 16; ++i) {
      set_origin(centre.ray, i, eye_f);
      set_dir(centre.ray, i,
              valid[i] ? rays.Direction(px[i], py[i]).cast<float>() : Eigen::Vector3f(0, 0, -1));
    }
    impl_->Intersect(valid, centre);
    for (int i = 0; i < 16; ++i) {
      if (!valid[i] || centre.hit.geomID[i] == RTC_INVALID_GEOMETRY_ID) continue;
      const SceneObject& object = scene.objects()[scene.triangle_objects()[centre.hit.primID[i]]];
      view.depth.at(px[i], py[i]) = centre.ray.tfar[i];
      view.labels.at(px[i], py[i]) = object.label;
      view.instances.at(px[i], py[i]) = object.instance;
    }

    // Stratified colour samples.
    Eigen::Vector3f sum[16];
    for (auto& s : sum) s.setZero();
    for (int sy = 0; sy < grid; ++sy) {
      for (int sx = 0; sx < grid; ++sx) {
        const auto sample = static_cast<uint32_t>(sy * grid + sx);
        RTCRayHit16& primary = packets->primary;
        InitRays(primary.ray);
        for (int i = 0; i < 16; ++i) {
          set_origin(primary.ray, i, eye_f);
          if (!valid[i]) {
            set_dir(primary.ray, i, Eigen::Vector3f(0, 0, -1));
            continue;
          }
          const auto seed = static_cast<uint32_t>(py[i] * w + px[i]);
          const float jx = (sx + Hash01(seed, sample, 3u)) / grid - 0.5f;
          const float jy = (sy + Hash01(seed, sample, 5u)) / grid - 0.5f;
          set_dir(primary.ray, i, JitteredDirection(rays, px[i], py[i], jx, jy));
        }
        impl_->Intersect(valid, primary);
        alignas(64) int lit_valid[16];
        Eigen::Vector3f albedo[16], n_s[16], p_s[16];
        for (int i = 0; i < 16; ++i) {
          lit_valid[i] = 0;
          if (!valid[i]) continue;
          const Eigen::Vector3f d(primary.ray.dir_x[i], primary.ray.dir_y[i], primary.ray.dir_z[i]);
          if (primary.hit.geomID[i] == RTC_INVALID_GEOMETRY_ID) {
            sum[i] += impl_->Sky(d);
            continue;
          }
          const SceneObject& object =
              scene.objects()[scene.triangle_objects()[primary.hit.primID[i]]];
          if (object.emissive) {
            sum[i] += object.material.base;
            continue;
          }
          Eigen::Vector3f n(primary.hit.Ng_x[i], primary.hit.Ng_y[i], primary.hit.Ng_z[i]);
          n.normalize();
          if (n.dot(d) > 0) n = -n;
          n_s[i] = n;
          p_s[i] = eye_f + primary.ray.tfar[i] * d;
          albedo[i] =
              impl_->textures.Albedo(object.material, p_s[i].cast<double>(), n.cast<double>());
          lit_valid[i] = -1;
        }
        // Ambient light, attenuated by ambient occlusion: cosine-weighted rays over the
        // hemisphere whose directions are seeded by the world position of the hit, so a surface
        // point gets the same occlusion in every view (the noise moves with the surface, like a
        // texture, instead of changing between the views of a scene).
        float open[16];
        for (float& o : open) o = 0.0f;
        for (int r = 0; r < options.ao_rays; ++r) {
          RTCRayHit16& ao = packets->ao;
          InitRays(ao.ray);
          for (int i = 0; i < 16; ++i) {
            set_origin(ao.ray, i, eye_f);
            set_dir(ao.ray, i, Eigen::Vector3f(0, 0, -1));
            if (!lit_valid[i]) continue;
            const Eigen::Vector3f& n = n_s[i];
            const Eigen::Vector3f t =
                (std::abs(n.x()) > 0.5f ? Eigen::Vector3f(0, 1, 0) : Eigen::Vector3f(1, 0, 0))
                    .cross(n)
                    .normalized();
            const Eigen::Vector3f b = n.cross(t);
            const auto cell = (p_s[i] * 200.0f).array().floor().cast<int>();  // 5 mm cells.
            const uint32_t seed = static_cast<uint32_t>(cell.x()) * 73856093u ^
                                  static_cast<uint32_t>(cell.y()) * 19349663u ^
                                  static_cast<uint32_t>(cell.z()) * 83492791u;
            const float u1 = Hash01(seed, static_cast<uint32_t>(r), 17u);
            const float u2 = Hash01(seed, static_cast<uint32_t>(r), 29u);
            const float radius = std::sqrt(u1), phi = 6.2831853f * u2;
            const Eigen::Vector3f dir = radius * std::cos(phi) * t + radius * std::sin(phi) * b +
                                        std::sqrt(std::max(0.0f, 1.0f - u1)) * n;
            set_origin(ao.ray, i, p_s[i] + 1e-3f * n);
            set_dir(ao.ray, i, dir);
            ao.ray.tfar[i] = static_cast<float>(light.ao_distance_m);
          }
          impl_->Occluded(lit_valid, ao.ray);
          for (int i = 0; i < 16; ++i) open[i] += lit_valid[i] && ao.ray.tfar[i] >= 0.0f;
        }
        Eigen::Vector3f ambient = light.ambient;
        if (light.outdoor) {
          ambient = ambient.cwiseProduct(0.5f * (light.sky_zenith + light.sky_horizon)) * 2.0f;
        }
        for (int i = 0; i < 16; ++i) {
          if (!lit_valid[i]) continue;
          const float visibility = options.ao_rays > 0 ? open[i] / options.ao_rays : 1.0f;
          sum[i] += albedo[i].cwiseProduct(ambient) * (0.25f + 0.75f * visibility);
        }
        // Direct light with shadow rays: the sun outdoors, the point lights indoors.
        const int num_lights = light.outdoor ? 1 : static_cast<int>(light.lights.size());
        for (int l = 0; l < num_lights; ++l) {
          RTCRay16& shadow = packets->shadow;
          InitRays(shadow);
          Eigen::Vector3f radiance[16];
          alignas(64) int shadow_valid[16];
          for (int i = 0; i < 16; ++i) {
            shadow_valid[i] = 0;
            if (!lit_valid[i]) continue;
            Eigen::Vector3f to_light;
            float distance = kInf;
            if (light.outdoor) {
              to_light = light.sun_direction.cast<float>();
              radiance[i] = light.sun_color;
            } else {
              to_light = light.lights[l].position.cast<float>() - p_s[i];
              distance = to_light.norm();
              to_light /= distance;
              radiance[i] = light.lights[l].intensity / std::max(0.25f, distance * distance);
              distance -= 0.05f;
            }
            const float cosine = n_s[i].dot(to_light);
            if (cosine <= 0.0f) continue;
            radiance[i] *= cosine;
            set_origin(shadow, i, p_s[i] + 1e-3f * n_s[i]);
            set_dir(shadow, i, to_light);
            shadow.tfar[i] = distance;
            shadow_valid[i] = -1;
          }
          impl_->Occluded(shadow_valid, shadow);
          for (int i = 0; i < 16; ++i) {
            if (shadow_valid[i] && shadow.tfar[i] >= 0.0f)
              sum[i] += albedo[i].cwiseProduct(radiance[i]);
          }
        }
      }
    }
    const float scale = options.exposure / static_cast<float>(options.aa_samples);
    for (int i = 0; i < 16; ++i) {
      if (!valid[i]) continue;
      for (int k = 0; k < 3; ++k) {
        // A soft shoulder keeps bright sky and lamps from clipping hard.
        const float v = sum[i][k] * scale;
        const float mapped = v < 0.8f ? v : 0.8f + 0.2f * (1.0f - std::exp(-(v - 0.8f) / 0.2f));
        view.rgb.at(px[i], py[i], k) = encode(std::clamp(mapped, 0.0f, 1.0f));
      }
    }
  });
  return view;
}

ImageU8 SceneTracer::Disocclusion(const Eigen::Vector3d& eye, const DepthMap& depth,
                                  const Eigen::Vector3d& capture_eye) const {
  const int w = depth.width(), h = depth.height();
  ImageU8 mask(w, h, 1, 0);
  const EquirectRays rays(w, h);
  const int64_t n = static_cast<int64_t>(w) * h;
  ParallelFor(0, (n + 15) / 16, [&](int64_t packet) {
    const auto storage = std::make_unique<RTCRay16>();  // 64-byte aligned, see RayPackets.
    RTCRay16& ray = *storage;
    InitRays(ray);
    alignas(64) int valid[16];
    int64_t index[16];
    for (int i = 0; i < 16; ++i) {
      index[i] = packet * 16 + i;
      valid[i] = 0;
      ray.org_x[i] = ray.org_y[i] = ray.org_z[i] = 0.0f;
      ray.dir_x[i] = ray.dir_y[i] = 0.0f;
      ray.dir_z[i] = -1.0f;
      if (index[i] >= n) continue;
      const int x = static_cast<int>(index[i] % w), y = static_cast<int>(index[i] / w);
      const float d = depth.at(x, y);
      if (std::isnan(d)) continue;
      if (std::isinf(d)) {
        // Sky: the capture eye sees this direction at infinity unless an object blocks it.
        const Eigen::Vector3d dir = rays.Direction(x, y);
        ray.org_x[i] = static_cast<float>(capture_eye.x());
        ray.org_y[i] = static_cast<float>(capture_eye.y());
        ray.org_z[i] = static_cast<float>(capture_eye.z());
        ray.dir_x[i] = static_cast<float>(dir.x());
        ray.dir_y[i] = static_cast<float>(dir.y());
        ray.dir_z[i] = static_cast<float>(dir.z());
        ray.tfar[i] = std::numeric_limits<float>::infinity();
        valid[i] = -1;
        continue;
      }
      const Eigen::Vector3d p = eye + static_cast<double>(d) * rays.Direction(x, y);
      Eigen::Vector3d to_p = p - capture_eye;
      const double distance = to_p.norm();
      if (distance < 1e-6) continue;
      to_p /= distance;
      ray.org_x[i] = static_cast<float>(capture_eye.x());
      ray.org_y[i] = static_cast<float>(capture_eye.y());
      ray.org_z[i] = static_cast<float>(capture_eye.z());
      ray.dir_x[i] = static_cast<float>(to_p.x());
      ray.dir_y[i] = static_cast<float>(to_p.y());
      ray.dir_z[i] = static_cast<float>(to_p.z());
      // Stop short of the point itself, with a margin for float precision.
      ray.tfar[i] = static_cast<float>(distance * (1.0 - 1e-4) - 2e-3);
      valid[i] = ray.tfar[i] > 0.0f ? -1 : 0;
    }
    impl_->Occluded(valid, ray);
    for (int i = 0; i < 16; ++i) {
      if (valid[i] && ray.tfar[i] < 0.0f) mask.data()[index[i]] = 1;
    }
  });
  return mask;
}

}  // namespace eyelevel
