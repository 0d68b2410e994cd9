#include "eyelevel/ldi/builder.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <string>
#include <unordered_map>
#include <unordered_set>
#include <vector>

#include "eyelevel/geometry/perspective.h"
#include "eyelevel/geometry/sphere.h"
#include "eyelevel/image/io.h"
#include "eyelevel/image/resample.h"
#include "eyelevel/util/log.h"
#include "eyelevel/util/threads.h"

namespace eyelevel {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();
// Depth given to sky in the local views (the networks need finite values); never stored.
constexpr float kSkyViewDepthM = 1000.0f;

// One pixel behind an edge where background must be synthesized.
struct SynthPixel {
  int x = 0;
  int y = 0;
  int step = 0;  // Distance from the edge along the walk (0 = the foreground edge pixel).
};

// The synthesis pixels of one edge on one side (walking down from cuts above the foreground, or
// up from cuts below it), for one range of columns: inpainted in one local view.
struct Chunk {
  int edge = 0;
  bool walk_down = true;
  float foreground_depth_m = 0.0f;
  float background_depth_m = 0.0f;  // +inf for sky.
  std::vector<SynthPixel> pixels;   // Sorted by (x, step).
  // Base-layer background pixel across the cut, per walk (indexed like `walks`).
  std::vector<int32_t> walk_anchor;
  std::vector<std::pair<int, int>> walks;  // [begin, end) ranges into `pixels`, one per column.
  PerspectiveCamera camera;
  bool sky = false;
};

double Millis(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - since)
      .count();
}

// Splits the walks of one edge side into column chunks of at most `max_columns` consecutive
// columns (circularly), starting after the largest gap so chunks never straddle one.
std::vector<std::vector<int>> SplitColumns(std::vector<int> columns, int width, int max_columns) {
  std::sort(columns.begin(), columns.end());
  columns.erase(std::unique(columns.begin(), columns.end()), columns.end());
  const int n = static_cast<int>(columns.size());
  int start = 0, largest_gap = -1;
  for (int i = 0; i < n; ++i) {
    const int next = columns[(i + 1) % n] + (i + 1 == n ? width : 0);
    if (next - columns[i] > largest_gap) {
      largest_gap = next - columns[i];
      start = (i + 1) % n;
    }
  }
  std::vector<std::vector<int>> chunks;
  int first = -1;
  for (int i = 0; i < n; ++i) {
    const int c = columns[(start + i) % n];
    const int unwrapped = c < columns[start] ? c + width : c;
    const int prev = i == 0 ? unwrapped
                            : (columns[(start + i - 1) % n] < columns[start]
                                   ? columns[(start + i - 1) % n] + width
                                   : columns[(start + i - 1) % n]);
    if (chunks.empty() || unwrapped - first >= max_columns || unwrapped - prev > 2) {
      chunks.emplace_back();
      first = unwrapped;
    }
    chunks.back().push_back(c);
  }
  return chunks;
}

// The local perspective view centred on a chunk: native resolution at the centre when it fits
// max_view_px, coarser otherwise.
PerspectiveCamera ChunkCamera(const Chunk& chunk, int width, int height, double context_deg,
                              int max_view_px) {
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  for (const SynthPixel& p : chunk.pixels)
    centre += EquirectPixelToDirection(p.x, p.y, width, height);
  centre.normalize();
  double radius = 0.0;
  for (const SynthPixel& p : chunk.pixels) {
    const Eigen::Vector3d d = EquirectPixelToDirection(p.x, p.y, width, height);
    radius = std::max(radius, std::acos(std::clamp(d.dot(centre), -1.0, 1.0)));
  }
  const double half_angle = std::min(DegToRad(75.0), radius + DegToRad(context_deg));
  const double focal = height / kPi;  // Equirect pixels per radian.
  int side = static_cast<int>(std::ceil(2.0 * std::tan(half_angle) * focal / 32.0)) * 32;
  side = std::clamp(side, 64, max_view_px);
  const LonLat ll = DirectionToLonLat(centre);
  PerspectiveCamera camera;
  camera.yaw_deg = RadToDeg(ll.lon);
  camera.pitch_deg = std::clamp(RadToDeg(ll.lat), -90.0, 90.0);
  camera.hfov_deg = RadToDeg(2.0 * half_angle);
  camera.width = side;
  camera.height = side;
  return camera;
}

// Bilinear sample of region pixels that are hole or context (others carry no data).
bool SampleKnown(const InpaintRegion& region, double u, double v, float* rgb, float* depth) {
  const int w = region.width(), h = region.height();
  const int u0 = static_cast<int>(std::floor(u)), v0 = static_cast<int>(std::floor(v));
  const double fu = u - u0, fv = v - v0;
  double sum_w = 0.0, sum_d = 0.0, sum_c[3] = {0.0, 0.0, 0.0};
  for (int dv = 0; dv <= 1; ++dv) {
    for (int du = 0; du <= 1; ++du) {
      const int uu = u0 + du, vv = v0 + dv;
      if (uu < 0 || vv < 0 || uu >= w || vv >= h) continue;
      if (!region.hole.at(uu, vv) && !region.context.at(uu, vv)) continue;
      const double wt = (du ? fu : 1.0 - fu) * (dv ? fv : 1.0 - fv) + 1e-9;
      sum_w += wt;
      sum_d += wt * region.depth.at(uu, vv);
      for (int c = 0; c < 3; ++c) sum_c[c] += wt * region.color.at(uu, vv, c);
    }
  }
  if (sum_w <= 0.0) return false;
  *depth = static_cast<float>(sum_d / sum_w);
  for (int c = 0; c < 3; ++c) rgb[c] = static_cast<float>(sum_c[c] / sum_w);
  return true;
}

// Drops context pixels within `iterations` pixels (8-neighbourhood) of the hole or of unknown
// pixels: at depth edges the captured colours mix foreground and background (anti-aliasing,
// blur), and the fill would carry the foreground's tint into the hidden layer. Keeps the context
// when eroding would empty it.
void ErodeContext(InpaintRegion& r, int iterations) {
  const int w = r.width(), h = r.height();
  for (int it = 0; it < iterations; ++it) {
    ImageU8 eroded = r.context;
    size_t left = 0;
    for (int v = 0; v < h; ++v) {
      for (int u = 0; u < w; ++u) {
        if (!r.context.at(u, v)) continue;
        bool border = false;
        for (int dv = -1; dv <= 1 && !border; ++dv) {
          for (int du = -1; du <= 1; ++du) {
            const int uu = u + du, vv = v + dv;
            if (uu < 0 || vv < 0 || uu >= w || vv >= h) continue;
            if (!r.context.at(uu, vv)) {
              border = true;
              break;
            }
          }
        }
        if (border) {
          eroded.at(u, v) = 0;
        } else {
          ++left;
        }
      }
    }
    if (left == 0) return;
    r.context = std::move(eroded);
  }
}

// Separates the anti-aliased mix at vertical cuts: the background pixel q next to a foreground
// edge pixel p holds a blend alpha p + (1 - alpha) b of the foreground and its own background b.
// b is estimated by the next background pixel beyond q, alpha by projecting q onto the segment
// b..p; q is then un-mixed to (q - alpha p) / (1 - alpha), and alpha is stored as p's matte
// toward q. The renderer draws p's fringe over q with that alpha, so the unshifted view is
// reproduced while a shifted one no longer drags a foreground tint along with the background.
void UnmixEdgeColors(Ldi& ldi, const Discontinuities& disc, double max_alpha) {
  const int w = ldi.width(), h = ldi.height();
  std::vector<uint8_t> unmixed(static_cast<size_t>(w) * h, 0);
  for (const DepthEdge& edge : disc.edges) {
    for (const int32_t p : edge.pixels) {
      const int x = p % w, y = p / w;
      for (const LinkDir dir : {kLinkUp, kLinkDown}) {
        if (!(disc.cuts.at(x, y) & LinkBit(dir))) continue;
        const int qy = y + (dir == kLinkUp ? -1 : 1), q2y = qy + (dir == kLinkUp ? -1 : 1);
        if (qy < 0 || qy >= h || q2y < 0 || q2y >= h) continue;
        const int32_t q = qy * w + x, q2 = q2y * w + x;
        LdiSample& fg = ldi.sample(p);
        LdiSample& bg = ldi.sample(q);
        const LdiSample& beyond = ldi.sample(q2);
        const int matte_index = dir == kLinkUp ? 0 : 1;
        if (!(bg.depth_m > fg.depth_m) || unmixed[q] || bg.link[dir] != q2) continue;
        double e2 = 0.0, proj = 0.0;
        for (int c = 0; c < 3; ++c) {
          const double e = fg.rgb[c] - beyond.rgb[c];
          e2 += e * e;
          proj += (bg.rgb[c] - beyond.rgb[c]) * e;
        }
        const double alpha = e2 < 1e-4 ? 0.0 : std::clamp(proj / e2, 0.0, max_alpha);
        fg.matte[matte_index] = static_cast<uint8_t>(std::lround(alpha * kMatteMax));
        const double a = fg.matte[matte_index] / static_cast<double>(kMatteMax);
        for (int c = 0; c < 3; ++c) {
          bg.rgb[c] = static_cast<float>(std::max(0.0, (bg.rgb[c] - a * fg.rgb[c]) / (1.0 - a)));
        }
        unmixed[q] = 1;
      }
    }
  }
}

}  // namespace

void LdiBuildOptions::Check() const {
  discontinuities.Check();
  if (!(max_shift_m > 0.0 && max_shift_m <= 5.0)) {
    throw Error("LDI: max shift must be in (0, 5] m, got " + std::to_string(max_shift_m));
  }
  if (!(synthesis_margin >= 1.0 && synthesis_margin <= 4.0)) {
    throw Error("LDI: synthesis margin must be in [1, 4]");
  }
  if (synthesis_pad_px < 0 || max_synthesis_px < 0) {
    throw Error("LDI: synthesis pad and width must not be negative");
  }
  if (!(context_deg > 0.0 && context_deg <= 30.0)) {
    throw Error("LDI: context margin must be in (0, 30] degrees");
  }
  if (context_erosion_px < 0 || context_erosion_px > 8) {
    throw Error("LDI: context erosion must be in [0, 8] pixels");
  }
  if (max_view_px < 64 || max_view_px > 1024 || max_view_px % 32 != 0) {
    throw Error("LDI: local view size must be a multiple of 32 in [64, 1024]");
  }
}

Ldi BuildLdi(const ColorImage& color, const DepthMap& depth, const LabelMap* labels,
             const ImageU16* instances, const Inpainter& inpainter, const LdiBuildOptions& options,
             LdiBuildStats* stats, const ImageF* boundary) {
  options.Check();
  EL_CHECK_EQ(color.rgb.channels(), 3);
  EL_CHECK_EQ(color.rgb.width(), depth.width());
  EL_CHECK_EQ(color.rgb.height(), depth.height());
  const int w = depth.width(), h = depth.height();
  LdiBuildStats local_stats;
  LdiBuildStats& st = stats ? *stats : local_stats;
  st = LdiBuildStats{};

  // Find the depth edges; the LDI takes the sharpened depth so geometry and edges agree.
  auto t0 = std::chrono::steady_clock::now();
  const Discontinuities disc =
      FindDiscontinuities(depth, labels, instances, options.discontinuities, boundary);
  const LabelMap no_labels;
  Ldi ldi = Ldi::FromImage(color.rgb, color.encoding, disc.depth,
                           labels && !labels->empty() ? *labels : no_labels);
  ldi.CutLinks(disc.cuts);
  st.edges = static_cast<int>(disc.edges.size());
  if (disc.edges.empty()) {
    st.discontinuity_ms = Millis(t0);
    return ldi;
  }
  if (options.unmix_edges) UnmixEdgeColors(ldi, disc, 0.9);
  st.discontinuity_ms = Millis(t0);

  // The inpainters see the (un-mixed) captured colours, in sRGB.
  ColorImage captured{ImageF(w, h, 3), color.encoding};
  for (int32_t i = 0; i < w * h; ++i) {
    const LdiSample& s = ldi.sample(i);
    float* out = captured.rgb.pixel(s.x, s.y);
    out[0] = s.rgb[0], out[1] = s.rgb[1], out[2] = s.rgb[2];
  }
  const ImageF srgb = color.encoding == ColorEncoding::kSrgb
                          ? std::move(captured.rgb)
                          : ConvertEncoding(captured, ColorEncoding::kSrgb).rgb;

  // Synthesis regions: walk from each vertical cut into the foreground, as far as the largest
  // shift can reveal, stopping where the background shows again.
  t0 = std::chrono::steady_clock::now();
  const int max_steps =
      options.max_synthesis_px > 0 ? options.max_synthesis_px : std::max(4, h / 8);
  const double jump = 1.0 + options.discontinuities.min_disparity_jump;
  const int max_columns = std::max(8, std::min(options.max_view_px - 64, w / 9));
  std::vector<Chunk> chunks;
  for (int e = 0; e < static_cast<int>(disc.edges.size()); ++e) {
    const DepthEdge& edge = disc.edges[e];
    for (const bool walk_down : {true, false}) {
      const LinkDir toward_bg = walk_down ? kLinkUp : kLinkDown;
      // Walks of this side, keyed by column.
      std::vector<std::pair<int, int>> starts;  // (pixel index, anchor index)
      for (const int32_t p : edge.pixels) {
        const int x = p % w, y = p / w;
        if (!(disc.cuts.at(x, y) & LinkBit(toward_bg))) continue;
        const auto [qx, qy] = ldi.Neighbor(x, y, toward_bg);
        if (qy != y + (walk_down ? -1 : 1)) continue;  // Never across a pole.
        // Only cuts whose far side is the background (a pixel can be the near side of one cut
        // and the far side of another).
        if (!(ldi.sample(qy * w + qx).depth_m > disc.depth.at(x, y))) continue;
        starts.emplace_back(p, qy * w + qx);
      }
      if (starts.empty()) continue;
      std::vector<int> columns;
      for (const auto& s : starts) columns.push_back(s.first % w);
      for (const std::vector<int>& cols : SplitColumns(columns, w, max_columns)) {
        Chunk chunk;
        chunk.edge = e;
        chunk.walk_down = walk_down;
        chunk.foreground_depth_m = edge.foreground_depth_m;
        chunk.background_depth_m = edge.background_depth_m;
        chunk.sky = !std::isfinite(edge.background_depth_m);
        std::vector<char> in_chunk(w, 0);
        for (const int c : cols) in_chunk[c] = 1;
        for (const auto& [p, anchor] : starts) {
          const int x = p % w;
          if (!in_chunk[x]) continue;
          const int y = p / w;
          const float d_fg = disc.depth.at(x, y);
          const float d_bg = ldi.sample(anchor).depth_m;
          const double lat = kPi * (0.5 - (y + 0.5) / h);
          const double parallax_px = options.max_shift_m * std::cos(lat) *
                                     (1.0 / d_fg - (std::isfinite(d_bg) ? 1.0 / d_bg : 0.0)) * h /
                                     kPi;
          const int steps = std::min(
              max_steps, static_cast<int>(std::ceil(parallax_px * options.synthesis_margin)) +
                             options.synthesis_pad_px);
          const double reveal = std::isfinite(d_bg) ? std::sqrt(double(d_fg) * d_bg) : kInf;
          const int begin = static_cast<int>(chunk.pixels.size());
          for (int k = 0; k < steps; ++k) {
            const int yy = y + (walk_down ? k : -k);
            if (yy < 0 || yy >= h) break;
            const float d = disc.depth.at(x, yy);
            // Background shows again (or sky): nothing hidden beyond.
            if (k > 0 && (!std::isfinite(d) || d >= reveal)) break;
            chunk.pixels.push_back({x, yy, k});
          }
          if (static_cast<int>(chunk.pixels.size()) == begin) continue;
          chunk.walks.emplace_back(begin, static_cast<int>(chunk.pixels.size()));
          chunk.walk_anchor.push_back(anchor);
        }
        if (!chunk.pixels.empty()) chunks.push_back(std::move(chunk));
      }
    }
  }

  // Local views: hole = the chunk's pixels, context = background-side pixels around them.
  std::vector<InpaintRegion> regions(chunks.size());
  ParallelFor(0, static_cast<int64_t>(chunks.size()), [&](int64_t ci) {
    Chunk& chunk = chunks[ci];
    chunk.camera = ChunkCamera(chunk, w, h, options.context_deg, options.max_view_px);
    std::unordered_map<int32_t, int> hole_pixels;
    for (const SynthPixel& p : chunk.pixels) hole_pixels.emplace(p.y * w + p.x, 1);
    // Context threshold per column: the geometric mean of the foreground and background depths
    // of the chunk's nearest walk, so a slanted foreground far from the edge is never taken for
    // background.
    std::vector<float> threshold(w, kInf);
    if (!chunk.sky) {
      std::vector<int> nearest(w, -1);
      for (size_t wi = 0; wi < chunk.walks.size(); ++wi) {
        const SynthPixel& first = chunk.pixels[chunk.walks[wi].first];
        const float d_fg = disc.depth.at(first.x, first.y);
        const float d_bg = ldi.sample(chunk.walk_anchor[wi]).depth_m;
        const float t = std::sqrt(d_fg * d_bg);
        threshold[first.x] = nearest[first.x] < 0 ? t : std::min(threshold[first.x], t);
        nearest[first.x] = 0;
      }
      // Columns without a walk take the value of the nearest column with one (circularly).
      std::vector<float> filled(threshold);
      std::vector<int> distance(w, w);
      for (int pass = 0; pass < 2; ++pass) {
        for (int step = 0; step < 2 * w; ++step) {
          const int x = pass == 0 ? step % w : (2 * w - 1 - step) % w;
          const int from = pass == 0 ? (x + w - 1) % w : (x + 1) % w;
          if (nearest[x] == 0) {
            distance[x] = 0;
          } else if (distance[from] + 1 < distance[x]) {
            distance[x] = distance[from] + 1;
            filled[x] = filled[from];
          }
        }
      }
      threshold = std::move(filled);
    }
    // Context = background-side pixels: reachable from the anchors across the cuts through
    // uncut captured links within a radius (Shih et al.'s context region), and farther than the
    // threshold (so gaps in the edges do not let the foreground in).
    std::unordered_set<int32_t> reachable;
    {
      int longest_walk = 0;
      for (const auto& [begin, end] : chunk.walks)
        longest_walk = std::max(longest_walk, end - begin);
      const int radius =
          longest_walk + 2 * static_cast<int>(std::ceil(options.context_deg * h / 180.0));
      std::vector<int32_t> frontier(chunk.walk_anchor.begin(), chunk.walk_anchor.end()), next;
      for (const int32_t a : frontier) reachable.insert(a);
      const int32_t base = w * h;
      for (int step = 0; step < radius && !frontier.empty(); ++step) {
        next.clear();
        for (const int32_t i : frontier) {
          for (const int32_t n : ldi.sample(i).link) {
            if (n == kNoSample || n >= base || hole_pixels.count(n)) continue;
            if (reachable.insert(n).second) next.push_back(n);
          }
        }
        frontier.swap(next);
      }
    }
    const int s = chunk.camera.width;
    InpaintRegion& r = regions[ci];
    r.color = ImageF(s, s, 3);
    r.depth = DepthMap(s, s, 1, 0.0f);
    r.context = ImageU8(s, s, 1, 0);
    r.hole = ImageU8(s, s, 1, 0);
    for (int v = 0; v < s; ++v) {
      for (int u = 0; u < s; ++u) {
        const Eigen::Vector3d dir = chunk.camera.PixelToDirection(u, v);
        const PixelCoord pc = DirectionToEquirectPixel(dir, w, h);
        const int ix = WrapColumn(static_cast<int>(std::lround(pc.x)), w);
        const int iy = std::clamp(static_cast<int>(std::lround(pc.y)), 0, h - 1);
        const int32_t p = iy * w + ix;
        if (hole_pixels.count(p)) {
          r.hole.at(u, v) = 1;
          continue;
        }
        const float d = disc.depth.at(ix, iy);
        const bool is_context =
            reachable.count(p) &&
            (chunk.sky ? !std::isfinite(d) : (std::isfinite(d) && d >= threshold[ix]));
        if (!is_context) continue;
        r.context.at(u, v) = 1;
        r.depth.at(u, v) = chunk.sky ? kSkyViewDepthM : d;
        // The pixel itself, not a blend: its neighbours may be foreground.
        const float* c = srgb.pixel(ix, iy);
        float* out = r.color.pixel(u, v);
        out[0] = c[0], out[1] = c[1], out[2] = c[2];
      }
    }
    if (chunk.sky) {
      for (size_t i = 0; i < r.depth.num_pixels(); ++i) {
        if (r.hole.data()[i]) r.depth.data()[i] = kSkyViewDepthM;
      }
    }
    ErodeContext(r, options.context_erosion_px);
    r.edges = ContextDepthEdges(r.depth, r.context);
  });
  st.regions = static_cast<int>(regions.size());
  st.regions_ms = Millis(t0);

  // Inpaint depth (sky regions keep their constant depth), then colour.
  t0 = std::chrono::steady_clock::now();
  {
    std::vector<InpaintRegion> finite;
    std::vector<size_t> finite_index;
    for (size_t i = 0; i < regions.size(); ++i) {
      if (!chunks[i].sky) {
        finite_index.push_back(i);
        finite.push_back(std::move(regions[i]));
      }
    }
    inpainter.InpaintDepth(finite);
    for (size_t k = 0; k < finite.size(); ++k) regions[finite_index[k]] = std::move(finite[k]);
  }
  st.inpaint_depth_ms = Millis(t0);
  t0 = std::chrono::steady_clock::now();
  inpainter.InpaintColor(regions);
  st.inpaint_color_ms = Millis(t0);

  // Merge: add the synthesized samples as layers behind the foreground, linked to the context.
  t0 = std::chrono::steady_clock::now();
  std::unordered_map<int32_t, std::vector<int32_t>> extra_at;  // pixel -> inpainted samples
  for (size_t ci = 0; ci < chunks.size(); ++ci) {
    const Chunk& chunk = chunks[ci];
    const InpaintRegion& r = regions[ci];
    std::unordered_map<int32_t, int32_t> chunk_sample;  // pixel -> sample of this chunk
    for (size_t wi = 0; wi < chunk.walks.size(); ++wi) {
      const auto [begin, end] = chunk.walks[wi];
      int32_t previous = kNoSample;
      for (int k = begin; k < end; ++k) {
        const SynthPixel& p = chunk.pixels[k];
        LdiSample s;
        s.x = p.x;
        s.y = p.y;
        s.label = ldi.sample(chunk.walk_anchor[wi]).label;
        const auto uv = chunk.camera.DirectionToPixel(EquirectPixelToDirection(p.x, p.y, w, h));
        float rgb[3] = {0.5f, 0.5f, 0.5f};
        float d = chunk.background_depth_m;
        if (!uv || !SampleKnown(r, (*uv)[0], (*uv)[1], rgb, &d)) {
          spdlog::debug("ldi: synthesis pixel ({}, {}) outside its view", p.x, p.y);
        }
        if (chunk.sky) {
          d = kInf;
        } else {
          // Never in front of the foreground it hides behind.
          const float d_fg = disc.depth.at(p.x, p.y);
          if (!std::isfinite(d) || d <= 0.0f) d = chunk.background_depth_m;
          d = std::max(d, static_cast<float>(d_fg * jump));
        }
        if (color.encoding == ColorEncoding::kLinear) {
          for (float& c : rgb) c = SrgbToLinear(c);
        }
        s.rgb = {rgb[0], rgb[1], rgb[2]};
        s.depth_m = d;
        // Reuse an inpainted sample at this pixel at (nearly) the same depth.
        const int32_t pixel = p.y * w + p.x;
        std::vector<int32_t>& here = extra_at[pixel];
        int32_t index = kNoSample;
        for (const int32_t other : here) {
          const float od = ldi.sample(other).depth_m;
          if ((std::isinf(od) && std::isinf(d)) || (std::abs(od - d) <= 0.03f * std::min(od, d))) {
            index = other;
            break;
          }
        }
        if (index == kNoSample) {
          s.layer = static_cast<uint8_t>(std::min<size_t>(here.size() + 1, 255));
          index = ldi.AddSample(s);
          here.push_back(index);
          ++st.inpainted_samples;
        }
        chunk_sample[pixel] = index;
        // Link along the walk, and the first sample to the background across the cut.
        const LinkDir forward = chunk.walk_down ? kLinkDown : kLinkUp;
        if (previous == kNoSample) {
          const int32_t anchor = chunk.walk_anchor[wi];
          ldi.Link(anchor, chunk.walk_down ? kLinkDown : kLinkUp, index);
        } else if (previous != index) {
          ldi.Link(previous, forward, index);
        }
        previous = index;
      }
    }
    // Horizontal links within the chunk.
    for (const auto& [pixel, index] : chunk_sample) {
      const int x = pixel % w, y = pixel / w;
      const auto [nx, ny] = ldi.Neighbor(x, y, kLinkRight);
      const auto it = chunk_sample.find(ny * w + nx);
      if (it != chunk_sample.end() && it->second != index) ldi.Link(index, kLinkRight, it->second);
    }
  }
  ldi.Canonicalize();
  st.merge_ms = Millis(t0);
  return ldi;
}

}  // namespace eyelevel
