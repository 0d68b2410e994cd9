#include "eyelevel/synth/path_tracer.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include <Eigen/Geometry>

#include "eyelevel/geometry/sphere.h"
#include "eyelevel/image/io.h"
#include "eyelevel/synth/labels.h"
#include "eyelevel/synth/tracer_impl.h"
#include "eyelevel/util/error.h"
#include "eyelevel/util/threads.h"

namespace eyelevel {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr float kInvPi = 0.318309886f;
constexpr uint8_t kSkyLabel = synth_labels::kSky;
constexpr int kMaxPassThrough = 8;  // Glass and window panes one path may cross.

float Luminance(const Eigen::Vector3f& c) {
  return 0.2126f * c.x() + 0.7152f * c.y() + 0.0722f * c.z();
}

// Counter-based random numbers: dimension `dim` of path (pixel, sample) of a view with `seed`.
// The same numbers whatever the threads or the order of the pixels.
class PathSampler {
 public:
  PathSampler(uint32_t pixel, uint32_t sample, uint32_t seed)
      : state_(Mix(pixel * 0x9E3779B1u ^ Mix(sample * 0x85EBCA77u ^ Mix(seed + 0x632BE5ABu)))) {}
  float Next() {
    state_ = Mix(state_ + 0x9E3779B9u * ++counter_);
    return static_cast<float>(state_ >> 8) * (1.0f / 16777216.0f);
  }

 private:
  static uint32_t Mix(uint32_t h) {
    h ^= h >> 16;
    h *= 0x7FEB352Du;
    h ^= h >> 15;
    h *= 0x846CA68Bu;
    h ^= h >> 16;
    return h;
  }
  uint32_t state_;
  uint32_t counter_ = 0;
};

// An orthonormal frame around unit n.
void Frame(const Eigen::Vector3f& n, Eigen::Vector3f* t, Eigen::Vector3f* b) {
  *t = (std::abs(n.x()) > 0.5f ? Eigen::Vector3f(0, 1, 0) : Eigen::Vector3f(1, 0, 0))
           .cross(n)
           .normalized();
  *b = n.cross(*t);
}

// Cosine-weighted direction around unit n.
Eigen::Vector3f SampleCosine(const Eigen::Vector3f& n, float u1, float u2) {
  Eigen::Vector3f t, b;
  Frame(n, &t, &b);
  const float r = std::sqrt(u1), phi = 6.2831853f * u2;
  return (r * std::cos(phi) * t + r * std::sin(phi) * b + std::sqrt(std::max(0.0f, 1.0f - u1)) * n)
      .normalized();
}

// Direction of a Phong lobe of exponent e around unit axis r.
Eigen::Vector3f SamplePhong(const Eigen::Vector3f& r, float e, float u1, float u2) {
  Eigen::Vector3f t, b;
  Frame(r, &t, &b);
  const float cos_t = std::pow(u1, 1.0f / (e + 1.0f));
  const float sin_t = std::sqrt(std::max(0.0f, 1.0f - cos_t * cos_t)), phi = 6.2831853f * u2;
  return (sin_t * std::cos(phi) * t + sin_t * std::sin(phi) * b + cos_t * r).normalized();
}

// Bilinear, wrapping lookup of a linear-RGB texture at (u, v) (OBJ convention: v up).
Eigen::Vector3f SampleTexture(const ImageF& texture, float u, float v) {
  const int w = texture.width(), h = texture.height();
  const float x = (u - std::floor(u)) * w - 0.5f, y = (1.0f - (v - std::floor(v))) * h - 0.5f;
  const int x0 = static_cast<int>(std::floor(x)), y0 = static_cast<int>(std::floor(y));
  const float ax = x - x0, ay = y - y0;
  auto at = [&](int xi, int yi) {
    xi = ((xi % w) + w) % w;
    yi = std::clamp(yi, 0, h - 1);
    return Eigen::Vector3f(texture.at(xi, yi, 0), texture.at(xi, yi, 1), texture.at(xi, yi, 2));
  };
  return (1 - ay) * ((1 - ax) * at(x0, y0) + ax * at(x0 + 1, y0)) +
         ay * ((1 - ax) * at(x0, y0 + 1) + ax * at(x0 + 1, y0 + 1));
}

// A closest-hit query from o along d (tnear 0, tfar infinite).
RTCRayHit RayHit(const Eigen::Vector3f& o, const Eigen::Vector3f& d) {
  RTCRayHit rh;
  rh.ray.org_x = o.x();
  rh.ray.org_y = o.y();
  rh.ray.org_z = o.z();
  rh.ray.dir_x = d.x();
  rh.ray.dir_y = d.y();
  rh.ray.dir_z = d.z();
  rh.ray.tnear = 0.0f;
  rh.ray.tfar = kInf;
  rh.ray.time = 0.0f;
  rh.ray.mask = 0xFFFFFFFFu;
  rh.ray.id = 0;
  rh.ray.flags = 0;
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.primID = RTC_INVALID_GEOMETRY_ID;
  return rh;
}

// Albedo of `object` at barycentrics (bu, bv) of triangle t, world point p, normal n: its
// texture at the interpolated uv, its flat tint, or its procedural material; in [0, 0.98].
Eigen::Vector3f SurfaceAlbedo(const SynthScene& scene, const TextureLibrary& textures,
                              const SceneObject& object, uint32_t t, float bu, float bv,
                              const Eigen::Vector3f& p, const Eigen::Vector3f& n) {
  Eigen::Vector3f albedo;
  if (object.texture) {
    const auto& uvs = scene.vertex_uvs();
    const auto& idx = scene.indices();
    const float bw = 1.0f - bu - bv;
    const uint32_t i0 = idx[3 * t], i1 = idx[3 * t + 1], i2 = idx[3 * t + 2];
    const float u = bw * uvs[2 * i0] + bu * uvs[2 * i1] + bv * uvs[2 * i2];
    const float v = bw * uvs[2 * i0 + 1] + bu * uvs[2 * i1 + 1] + bv * uvs[2 * i2 + 1];
    albedo = SampleTexture(*object.texture, u, v).cwiseProduct(object.tint);
  } else if (object.flat) {
    albedo = object.tint;
  } else {
    albedo = textures.Albedo(object.material, p.cast<double>(), n.cast<double>())
                 .cwiseProduct(object.tint);
  }
  return albedo.cwiseMax(0.0f).cwiseMin(0.98f);
}

// Triangles sampled in proportion to a weight (area x power): an area light set.
struct TriangleLights {
  std::vector<uint32_t> triangles;
  std::vector<float> cdf;  // triangles.size() + 1 entries, last = 1.
  std::vector<float> probability;
  std::vector<float> area;

  bool empty() const { return triangles.empty(); }
  void Finish(const std::vector<double>& weights) {
    double total = 0.0;
    for (double w : weights) total += w;
    cdf.assign(weights.size() + 1, 0.0f);
    probability.resize(weights.size());
    double run = 0.0;
    for (size_t i = 0; i < weights.size(); ++i) {
      run += weights[i];
      cdf[i + 1] = static_cast<float>(run / total);
      probability[i] = static_cast<float>(weights[i] / total);
    }
    if (!cdf.empty()) cdf.back() = 1.0f;
  }
  size_t Pick(float u) const {
    const auto it = std::upper_bound(cdf.begin(), cdf.end(), u);
    return std::min(triangles.size() - 1,
                    static_cast<size_t>(std::max<ptrdiff_t>(0, it - cdf.begin() - 1)));
  }
};

// Edge-aware a-trous wavelet filter (Dammertz et al. 2010) of the demodulated radiance
// (radiance / albedo, the irradiance, which is smooth where texture is not): four passes of a
// 5 x 5 B3-spline kernel with holes (steps 1, 2, 4, 8 pixels, so 61 x 61 pixels in all), whose
// taps stop at other instances and at depth steps; the albedo is multiplied back, so texture
// stays sharp. Sky, lamps, glass and mirrors (albedo 0) are left as they are.
void Denoise(PathTracedView& view) {
  const int w = view.radiance.width(), h = view.radiance.height();
  ImageF irradiance(w, h, 3, 0.0f);
  ImageU8 filtered(w, h, 1, 0);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      bool ok = std::isfinite(view.depth.at(x, y));
      for (int k = 0; k < 3 && ok; ++k) ok = view.albedo.at(x, y, k) >= 0.01f;
      if (!ok) continue;
      filtered.at(x, y) = 1;
      for (int k = 0; k < 3; ++k) {
        irradiance.at(x, y, k) = view.radiance.at(x, y, k) / view.albedo.at(x, y, k);
      }
    }
  }
  static constexpr float kKernel[3] = {3.0f / 8.0f, 1.0f / 4.0f, 1.0f / 16.0f};
  ImageF next = irradiance;
  for (int step = 1; step <= 8; step *= 2) {
    ParallelFor(0, h, [&](int64_t row) {
      const int y = static_cast<int>(row);
      for (int x = 0; x < w; ++x) {
        if (!filtered.at(x, y)) continue;
        const float d0 = view.depth.at(x, y);
        const uint16_t instance = view.instances.at(x, y);
        // Depth tolerance grows with the step: planes seen at an angle change depth smoothly.
        const float tolerance = 0.01f * static_cast<float>(step) * d0;
        Eigen::Vector3f sum = Eigen::Vector3f::Zero();
        float weight = 0.0f;
        for (int dy = -2; dy <= 2; ++dy) {
          const int yy = y + dy * step;
          if (yy < 0 || yy >= h) continue;
          for (int dx = -2; dx <= 2; ++dx) {
            const int xx = WrapColumn(x + dx * step, w);
            if (!filtered.at(xx, yy) || view.instances.at(xx, yy) != instance) continue;
            const float rel = (view.depth.at(xx, yy) - d0) / tolerance;
            const float wgt = kKernel[std::abs(dx)] * kKernel[std::abs(dy)] * std::exp(-rel * rel);
            for (int k = 0; k < 3; ++k) sum[k] += wgt * irradiance.at(xx, yy, k);
            weight += wgt;
          }
        }
        if (weight > 0.0f) {
          for (int k = 0; k < 3; ++k) next.at(x, y, k) = sum[k] / weight;
        }
      }
    });
    std::swap(irradiance, next);
  }
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      if (!filtered.at(x, y)) continue;
      for (int k = 0; k < 3; ++k) {
        view.radiance.at(x, y, k) = irradiance.at(x, y, k) * view.albedo.at(x, y, k);
      }
    }
  }
}

}  // namespace

struct PathTracer::Lights {
  TriangleLights emitters;  // Emissive triangles.
  TriangleLights portals;   // Window panes onto the environment.
};

void PathTraceOptions::Check() const {
  if (width <= 0 || height <= 0 || width != 2 * height) {
    throw Error("path-trace size must be 2:1, got " + std::to_string(width) + "x" +
                std::to_string(height));
  }
  if (samples < 1 || samples > 4096) throw Error("path samples must be in 1..4096");
  if (bounces < 0 || bounces > 16) throw Error("path bounces must be in 0..16");
  if (!(max_contribution >= 0.0f)) throw Error("the largest light contribution must be >= 0");
}

PathTracer::PathTracer(const SceneTracer& tracer)
    : tracer_(tracer), lights_(std::make_unique<Lights>()) {
  const SynthScene& scene = tracer.impl_->scene;
  const auto& v = scene.vertices();
  const auto& idx = scene.indices();
  std::vector<double> emitter_weight, portal_weight;
  for (size_t t = 0; t < scene.num_triangles(); ++t) {
    const SceneObject& object = scene.objects()[scene.triangle_objects()[t]];
    const bool emits = object.emission.maxCoeff() > 0.0f;
    if (!emits && !object.portal) continue;
    auto vertex = [&](int k) {
      const uint32_t i = idx[3 * t + k];
      return Eigen::Vector3d(v[3 * i], v[3 * i + 1], v[3 * i + 2]);
    };
    const double area = 0.5 * (vertex(1) - vertex(0)).cross(vertex(2) - vertex(0)).norm();
    if (!(area > 1e-12)) continue;
    TriangleLights& set = emits ? lights_->emitters : lights_->portals;
    set.triangles.push_back(static_cast<uint32_t>(t));
    set.area.push_back(static_cast<float>(area));
    (emits ? emitter_weight : portal_weight)
        .push_back(area * (emits ? std::max(1e-6f, Luminance(object.emission)) : 1.0));
  }
  lights_->emitters.Finish(emitter_weight);
  lights_->portals.Finish(portal_weight);
}

PathTracer::~PathTracer() = default;

int PathTracer::num_emissive_triangles() const {
  return static_cast<int>(lights_->emitters.triangles.size());
}
int PathTracer::num_portal_triangles() const {
  return static_cast<int>(lights_->portals.triangles.size());
}

Eigen::Vector3f PathTracer::TracePath(const Eigen::Vector3f& origin, const Eigen::Vector3f& dir,
                                      uint32_t pixel, uint32_t sample,
                                      const PathTraceOptions& options) const {
  const SceneTracer::Impl& impl = *tracer_.impl_;
  const SynthScene& scene = impl.scene;
  const SceneLighting& lighting = scene.lighting;
  const EnvironmentMap* environment = lighting.environment.get();
  const auto& verts = scene.vertices();
  const auto& normals = scene.vertex_normals();
  const auto& indices = scene.indices();
  const bool nee = options.next_event;
  const bool sample_environment = nee && environment && lighting.outdoor;
  // Indoors, the environment is sampled twice, by points on the window panes (good for the sky)
  // and by its own importance (good for the sun), the two weighted by the balance heuristic.
  const bool mis_environment = nee && environment && !lighting.outdoor;
  PathSampler rng(pixel, sample, options.seed);
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);

  auto vertex = [&](uint32_t t, int k) {
    const uint32_t i = indices[3 * t + k];
    return Eigen::Vector3f(verts[3 * i], verts[3 * i + 1], verts[3 * i + 2]);
  };
  auto environment_radiance = [&](const Eigen::Vector3f& d) -> Eigen::Vector3f {
    return environment ? environment->Radiance(d) : Eigen::Vector3f::Zero();
  };
  // Visibility of the segment from p (offset along n) to distance `distance` along w.
  auto visible = [&](const Eigen::Vector3f& p, const Eigen::Vector3f& w, float distance) {
    RTCRay ray;
    ray.org_x = p.x();
    ray.org_y = p.y();
    ray.org_z = p.z();
    ray.dir_x = w.x();
    ray.dir_y = w.y();
    ray.dir_z = w.z();
    ray.tnear = 0.0f;
    ray.tfar = distance;
    ray.time = 0.0f;
    ray.mask = 0xFFFFFFFFu;
    ray.id = 0;
    ray.flags = 0;
    rtcOccluded1(impl.rtc_scene, &context, &ray);
    return ray.tfar >= 0.0f;
  };
  int depth = 0;  // Index of the path vertex being shaded (0 = what the eye sees).
  // Indirect light only: light reaching the eye after one more bounce is clamped.
  auto clamp_contribution = [&](const Eigen::Vector3f& c) -> Eigen::Vector3f {
    if (options.max_contribution <= 0.0f || depth == 0) return c;
    const float l = Luminance(c);
    return l > options.max_contribution ? c * (options.max_contribution / l) : c;
  };
  // One light sample from an area-light set: adds f * L * cos / pdf for a point on a triangle.
  auto sample_triangles = [&](const TriangleLights& set, bool portal, const Eigen::Vector3f& p,
                              const Eigen::Vector3f& n, const Eigen::Vector3f& ns,
                              const Eigen::Vector3f& f) -> Eigen::Vector3f {
    const float u0 = rng.Next(), u1 = rng.Next(), u2 = rng.Next();
    if (set.empty()) return Eigen::Vector3f::Zero();
    const size_t k = set.Pick(u0);
    const uint32_t t = set.triangles[k];
    const float su = std::sqrt(u1);
    const Eigen::Vector3f a = vertex(t, 0), b = vertex(t, 1), c = vertex(t, 2);
    const Eigen::Vector3f q = (1 - su) * a + su * (1 - u2) * b + su * u2 * c;
    Eigen::Vector3f w = q - p;
    const float distance2 = w.squaredNorm();
    if (!(distance2 > 1e-10f)) return Eigen::Vector3f::Zero();
    const float distance = std::sqrt(distance2);
    w /= distance;
    const float cos_p = ns.dot(w);
    if (cos_p <= 0.0f || n.dot(w) <= 0.0f) return Eigen::Vector3f::Zero();
    const Eigen::Vector3f nl = (b - a).cross(c - a).normalized();
    const float cos_l = std::abs(nl.dot(w));
    if (cos_l < 1e-6f) return Eigen::Vector3f::Zero();
    const float pdf = set.probability[k] / set.area[k] * distance2 / cos_l;
    // Portals share the directions with environment sampling: balance heuristic.
    const float pdf_other = portal && mis_environment ? environment->Pdf(w) : 0.0f;
    const SceneObject& light = scene.objects()[scene.triangle_objects()[t]];
    const Eigen::Vector3f radiance =
        portal ? Eigen::Vector3f(environment_radiance(w).cwiseProduct(light.transmission))
               : light.emission;
    if (radiance.maxCoeff() <= 0.0f) return Eigen::Vector3f::Zero();
    if (!visible(p, w, distance * (1.0f - 1e-4f) - 1e-3f)) return Eigen::Vector3f::Zero();
    return clamp_contribution(f.cwiseProduct(radiance) * (cos_p / (pdf + pdf_other)));
  };
  // Environment light through window panes: follows the ray from p along w through portals until
  // it leaves the scene (returns the panes' transmission and adds the portal-sampling density of
  // the crossed panes to *portal_pdf) or hits anything else (returns zero).
  auto through_portals = [&](const Eigen::Vector3f& p, const Eigen::Vector3f& w,
                             float* portal_pdf) -> Eigen::Vector3f {
    Eigen::Vector3f transmission = Eigen::Vector3f::Ones();
    Eigen::Vector3f q = p;
    float travelled = 0.0f;
    for (int k = 0; k <= kMaxPassThrough; ++k) {
      RTCRayHit ray = RayHit(q, w);
      rtcIntersect1(impl.rtc_scene, &context, &ray);
      if (ray.hit.geomID == RTC_INVALID_GEOMETRY_ID) return transmission;
      const uint32_t t = ray.hit.primID;
      const SceneObject& pane = scene.objects()[scene.triangle_objects()[t]];
      if (!pane.portal) return Eigen::Vector3f::Zero();
      travelled += ray.ray.tfar;
      const auto found =
          std::lower_bound(lights_->portals.triangles.begin(), lights_->portals.triangles.end(), t);
      if (found != lights_->portals.triangles.end() && *found == t) {
        const size_t index = static_cast<size_t>(found - lights_->portals.triangles.begin());
        const Eigen::Vector3f nl(ray.hit.Ng_x, ray.hit.Ng_y, ray.hit.Ng_z);
        const float cos_l = std::abs(nl.normalized().dot(w));
        if (cos_l > 1e-6f) {
          *portal_pdf += lights_->portals.probability[index] / lights_->portals.area[index] *
                         travelled * travelled / cos_l;
        }
      }
      transmission = transmission.cwiseProduct(pane.transmission);
      q = q + (ray.ray.tfar + 1e-3f) * w;
      travelled += 1e-3f;
    }
    return Eigen::Vector3f::Zero();
  };

  Eigen::Vector3f radiance = Eigen::Vector3f::Zero();
  Eigen::Vector3f beta = Eigen::Vector3f::Ones();
  Eigen::Vector3f o = origin, d = dir;
  bool specular = true;       // The last scattering was the camera or a specular lobe.
  bool diffuse_seen = false;  // A diffuse bounce happened on the way.
  int passes = 0;
  while (depth <= options.bounces + 1) {
    RTCRayHit rh = RayHit(o, d);
    rtcIntersect1(impl.rtc_scene, &context, &rh);
    if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) {
      // The environment, where no light sample accounted for it.
      if (specular || !nee) {
        radiance += beta.cwiseProduct(environment_radiance(d));
      }
      break;
    }
    const uint32_t t = rh.hit.primID;
    const SceneObject& object = scene.objects()[scene.triangle_objects()[t]];
    const Eigen::Vector3f p = o + rh.ray.tfar * d;
    Eigen::Vector3f n(rh.hit.Ng_x, rh.hit.Ng_y, rh.hit.Ng_z);
    n.normalize();
    if (n.dot(d) > 0.0f) n = -n;

    // Window panes and glass: colour rays pass through.
    const bool pass = object.portal || (object.opacity < 1.0f && rng.Next() >= object.opacity);
    if (pass) {
      if (++passes > kMaxPassThrough) break;
      beta = beta.cwiseProduct(object.transmission);
      o = p + 1e-3f * d;
      continue;
    }
    // Light leaving the surface itself.
    const Eigen::Vector3f emission = object.emissive ? object.material.base : object.emission;
    if (emission.maxCoeff() > 0.0f && (specular || !nee)) {
      const Eigen::Vector3f light = beta.cwiseProduct(emission);
      radiance += clamp_contribution(light);
    }
    if (object.emissive || depth == options.bounces + 1) break;

    // Shading frame and albedo.
    const float bu = rh.hit.u, bv = rh.hit.v, bw = 1.0f - bu - bv;
    Eigen::Vector3f ns = n;
    const uint32_t i0 = indices[3 * t], i1 = indices[3 * t + 1], i2 = indices[3 * t + 2];
    const Eigen::Vector3f n0(normals[3 * i0], normals[3 * i0 + 1], normals[3 * i0 + 2]);
    if (n0.squaredNorm() > 0.5f) {
      const Eigen::Vector3f n1(normals[3 * i1], normals[3 * i1 + 1], normals[3 * i1 + 2]);
      const Eigen::Vector3f n2(normals[3 * i2], normals[3 * i2 + 1], normals[3 * i2 + 2]);
      Eigen::Vector3f interpolated = bw * n0 + bu * n1 + bv * n2;
      if (interpolated.squaredNorm() > 1e-8f) {
        interpolated.normalize();
        if (interpolated.dot(n) < 0.0f) interpolated = -interpolated;
        ns = interpolated;
      }
    }
    const Eigen::Vector3f albedo = SurfaceAlbedo(scene, impl.textures, object, t, bu, bv, p, n);
    // After a diffuse bounce, glossy lobes are treated as diffuse: the paths diffuse -> glossy ->
    // small lamp are caustics that unidirectional tracing finds only by chance (fireflies).
    const float spec = diffuse_seen ? 0.0f : std::clamp(object.specular, 0.0f, 1.0f);
    const Eigen::Vector3f p_out = p + 1e-3f * n;

    // Next-event estimation for the diffuse lobe: one sample of each kind of light.
    if (nee && spec < 1.0f) {
      const Eigen::Vector3f f = beta.cwiseProduct(albedo) * ((1.0f - spec) * kInvPi);
      radiance += sample_triangles(lights_->emitters, false, p_out, n, ns, f);
      if (mis_environment && !lights_->portals.empty()) {
        // One sample from the mixture of portal and environment sampling (one-sample MIS with
        // the balance heuristic): the density of the direction is the mean of the two.
        if (rng.Next() < 0.5f) {
          radiance += 2.0f * sample_triangles(lights_->portals, true, p_out, n, ns, f);
        } else {
          const float u1 = rng.Next(), u2 = rng.Next();
          float pdf = 0.0f;
          const Eigen::Vector3f w = environment->Sample(u1, u2, &pdf);
          const float cos_p = ns.dot(w);
          if (pdf > 0.0f && cos_p > 0.0f && n.dot(w) > 0.0f) {
            float portal_pdf = 0.0f;
            const Eigen::Vector3f transmission = through_portals(p_out, w, &portal_pdf);
            if (transmission.maxCoeff() > 0.0f) {
              radiance += clamp_contribution(
                  f.cwiseProduct(environment->Radiance(w)).cwiseProduct(transmission) *
                  (cos_p / (0.5f * (pdf + portal_pdf))));
            }
          }
        }
      } else if (environment) {
        radiance += sample_triangles(lights_->portals, true, p_out, n, ns, f);
      }
      if (sample_environment) {
        const float u1 = rng.Next(), u2 = rng.Next();
        float pdf = 0.0f;
        const Eigen::Vector3f w = environment->Sample(u1, u2, &pdf);
        const float cos_p = ns.dot(w);
        if (pdf > 0.0f && cos_p > 0.0f && n.dot(w) > 0.0f && visible(p_out, w, kInf)) {
          radiance += clamp_contribution(f.cwiseProduct(environment->Radiance(w)) * (cos_p / pdf));
        }
      }
    }

    // Scatter: the glossy lobe with probability `spec`, else the diffuse one.
    const float choice = rng.Next(), u1 = rng.Next(), u2 = rng.Next();
    Eigen::Vector3f w;
    if (choice < spec) {
      const Eigen::Vector3f mirror = d - 2.0f * d.dot(ns) * ns;
      w = object.gloss_exponent > 0.0f ? SamplePhong(mirror, object.gloss_exponent, u1, u2)
                                       : mirror;
      if (w.dot(n) <= 0.0f) break;
      specular = true;
    } else {
      w = SampleCosine(ns, u1, u2);
      if (w.dot(n) <= 0.0f) w = SampleCosine(n, u1, u2);
      beta = beta.cwiseProduct(albedo);
      specular = false;
      diffuse_seen = true;
      // The last vertex's light comes from next-event estimation alone.
      if (nee && depth == options.bounces) break;
    }
    if (beta.maxCoeff() <= 0.0f) break;
    o = p_out;
    d = w;
    ++depth;
  }
  return radiance;
}

PathTracedView PathTracer::Render(const Eigen::Vector3d& eye,
                                  const PathTraceOptions& options) const {
  options.Check();
  const SceneTracer::Impl& impl = *tracer_.impl_;
  const SynthScene& scene = impl.scene;
  const int w = options.width, h = options.height;
  PathTracedView view;
  view.radiance = ImageF(w, h, 3, 0.0f);
  view.albedo = ImageF(w, h, 3, 0.0f);
  view.depth = DepthMap(w, h, 1, kInf);
  view.labels = LabelMap(w, h, 1, kSkyLabel);
  view.instances = ImageU16(w, h, 1, 0);
  const EquirectRays rays(w, h);
  const Eigen::Vector3f eye_f = eye.cast<float>();
  const int grid = std::max(1, static_cast<int>(std::floor(std::sqrt(options.samples))));

  ParallelFor(0, h, [&](int64_t row) {
    const int y = static_cast<int>(row);
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    for (int x = 0; x < w; ++x) {
      // Pixel centre: depth, labels, instances (and the albedo for the denoiser).
      const Eigen::Vector3f centre = rays.Direction(x, y).cast<float>();
      RTCRayHit rh = RayHit(eye_f, centre);
      rtcIntersect1(impl.rtc_scene, &context, &rh);
      if (rh.hit.geomID != RTC_INVALID_GEOMETRY_ID) {
        const SceneObject& object = scene.objects()[scene.triangle_objects()[rh.hit.primID]];
        view.depth.at(x, y) = rh.ray.tfar;
        view.labels.at(x, y) = object.label;
        view.instances.at(x, y) = object.instance;
      }
      // Jittered paths (a stratified grid for the first grid^2 samples, then random).
      const auto pixel = static_cast<uint32_t>(y * w + x);
      Eigen::Vector3f sum = Eigen::Vector3f::Zero();
      for (int s = 0; s < options.samples; ++s) {
        PathSampler jitter(pixel, static_cast<uint32_t>(s), options.seed ^ 0xA511E9B3u);
        float jx = jitter.Next(), jy = jitter.Next();
        if (s < grid * grid) {
          jx = (static_cast<float>(s % grid) + jx) / static_cast<float>(grid);
          jy = (static_cast<float>(s / grid) + jy) / static_cast<float>(grid);
        }
        const Eigen::Vector3f d =
            EquirectPixelToDirection(x + jx - 0.5, y + jy - 0.5, w, h).cast<float>();
        sum += TracePath(eye_f, d, pixel, static_cast<uint32_t>(s), options);
      }
      sum /= static_cast<float>(options.samples);
      for (int k = 0; k < 3; ++k) view.radiance.at(x, y, k) = sum[k];
      // Albedo of the pixel-centre hit (textures included), for demodulation.
      if (rh.hit.geomID != RTC_INVALID_GEOMETRY_ID) {
        const SceneObject& object = scene.objects()[scene.triangle_objects()[rh.hit.primID]];
        if (!object.emissive && object.emission.maxCoeff() <= 0.0f && !object.portal &&
            object.opacity >= 1.0f) {
          const Eigen::Vector3f p = eye_f + rh.ray.tfar * centre;
          Eigen::Vector3f n(rh.hit.Ng_x, rh.hit.Ng_y, rh.hit.Ng_z);
          n.normalize();
          const Eigen::Vector3f albedo =
              SurfaceAlbedo(scene, impl.textures, object, rh.hit.primID, rh.hit.u, rh.hit.v, p, n);
          if (object.specular < 0.5f) {
            for (int k = 0; k < 3; ++k) view.albedo.at(x, y, k) = albedo[k];
          }
        }
      }
    }
  });

  if (options.denoise) Denoise(view);
  return view;
}

FilmOptions RandomFilm(Rng& rng) {
  FilmOptions film;
  film.exposure_ev = static_cast<float>(rng.Uniform(-0.8, 0.8));
  // A colour-temperature error: warm or cool, plus a little green-magenta tint.
  const float temperature = static_cast<float>(rng.Uniform(-0.12, 0.12));
  const float tint = static_cast<float>(rng.Uniform(-0.04, 0.04));
  film.white_balance = Eigen::Vector3f(1.0f + temperature, 1.0f + tint, 1.0f - temperature);
  return film;
}

float ExposureScale(const ImageF& radiance, const FilmOptions& film) {
  EL_CHECK_EQ(radiance.channels(), 3);
  const int w = radiance.width(), h = radiance.height();
  // The log-average luminance, solid-angle weighted.
  double log_sum = 0.0, weight_sum = 0.0;
  for (int y = 0; y < h; ++y) {
    const double wgt = std::cos(EquirectPixelToLonLat(0, y, w, h).lat);
    for (int x = 0; x < w; ++x) {
      const Eigen::Vector3f c(radiance.at(x, y, 0), radiance.at(x, y, 1), radiance.at(x, y, 2));
      log_sum += wgt * std::log(1e-4 + std::max(0.0f, Luminance(c)));
      weight_sum += wgt;
    }
  }
  const double average = std::exp(log_sum / std::max(1e-9, weight_sum));
  return static_cast<float>(film.key / std::max(1e-6, average) * std::exp2(film.exposure_ev));
}

ImageF DevelopFilm(const ImageF& radiance, const FilmOptions& film) {
  EL_CHECK_EQ(radiance.channels(), 3);
  const int w = radiance.width(), h = radiance.height();
  const float scale = film.fixed_scale > 0.0f ? film.fixed_scale : ExposureScale(radiance, film);
  ImageF out(w, h, 3);
  auto& values = out.values();
  const auto& in = radiance.values();
  for (size_t i = 0; i < in.size(); i += 3) {
    for (int k = 0; k < 3; ++k) {
      const float v = std::max(0.0f, in[i + k] * scale * film.white_balance[k]);
      // Filmic curve (a rational fit of the ACES reference rendering), 1 at white.
      const float mapped = (v * (2.51f * v + 0.03f)) / (v * (2.43f * v + 0.59f) + 0.14f);
      values[i + k] = LinearToSrgb(std::clamp(mapped, 0.0f, 1.0f));
    }
  }
  return out;
}

}  // namespace eyelevel
