// PatchMatch hole synthesis (Barnes et al. 2009) in the expectation-maximisation scheme of
// Wexler et al. 2007: a nearest-neighbour field maps every hole pixel's patch to a source patch
// lying wholly in the context, and each hole pixel becomes the weighted vote of the source pixels
// of all hole patches overlapping it. Coarse to fine over a small pyramid; the coarsest level is
// initialised by onion peeling from the context boundary inwards.
#include "eyelevel/inpaint/exemplar.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "eyelevel/inpaint/diffusion_fill.h"
#include "eyelevel/util/threads.h"

namespace eyelevel {
namespace {

constexpr int kPatchRadius = 3;         // 7 x 7 patches.
constexpr int kMaxLevels = 3;           // Pyramid levels, finest included.
constexpr int kMinLevelSidePx = 24;     // Smaller side of the coarsest level, at least.
constexpr int kCoarsestIterations = 6;  // EM iterations at the coarsest level.
constexpr int kFinerIterations = 4;     // EM iterations at each finer level.
constexpr int kInitRandomSamples = 6;   // Uniform source guesses per pixel while onion peeling.
// Weight of the squared source-to-target distance (in units of the level's diagonal) added to
// the mean squared colour difference: among equal matches the nearest source wins.
constexpr float kSpatialWeight = 0.002f;
constexpr float kInf = std::numeric_limits<float>::infinity();

// SplitMix64: a small generator whose output is fixed by the seed on every platform.
class Rng {
 public:
  explicit Rng(uint64_t seed) : state_(seed) {}
  uint64_t Next() {
    uint64_t z = (state_ += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  // Uniform integer in [0, n), n > 0.
  int Uniform(int n) { return static_cast<int>((Next() >> 33) % static_cast<uint64_t>(n)); }
  // Uniform integer in [-r, r].
  int Symmetric(int r) { return Uniform(2 * r + 1) - r; }

 private:
  uint64_t state_;
};

// One pyramid level of a region. Colour is valid at context pixels and, once initialised, at
// hole pixels; every other pixel is zero and never read.
struct Level {
  int w = 0;
  int h = 0;
  std::vector<float> color;     // 3 floats per pixel.
  std::vector<uint8_t> ctx;     // Context pixel.
  std::vector<uint8_t> hole;    // Pixel to synthesize.
  std::vector<uint8_t> source;  // Centre of a patch lying wholly inside the image and context.
  std::vector<int> sources;     // Indices of the source centres.
  std::vector<int> nearest;     // Per pixel: a nearby source centre (4-neighbour BFS).
  std::vector<int> hole_px;     // Indices of the hole pixels, raster order.

  int Index(int x, int y) const { return y * w + x; }
};

// Marks source centres for patches of radius r and the nearest source of every pixel. Returns
// false when the level has no source.
bool FindSources(Level& level, int r) {
  const int w = level.w;
  const int h = level.h;
  // Integral image of the context.
  std::vector<int> integral(static_cast<size_t>(w + 1) * (h + 1), 0);
  for (int y = 0; y < h; ++y) {
    int row_sum = 0;
    for (int x = 0; x < w; ++x) {
      row_sum += level.ctx[level.Index(x, y)] != 0;
      integral[static_cast<size_t>(y + 1) * (w + 1) + x + 1] =
          integral[static_cast<size_t>(y) * (w + 1) + x + 1] + row_sum;
    }
  }
  auto box = [&](int x0, int y0, int x1, int y1) {  // Inclusive-exclusive corners.
    const auto at = [&](int x, int y) { return integral[static_cast<size_t>(y) * (w + 1) + x]; };
    return at(x1, y1) - at(x0, y1) - at(x1, y0) + at(x0, y0);
  };
  const int full = (2 * r + 1) * (2 * r + 1);
  level.source.assign(static_cast<size_t>(w) * h, 0);
  level.sources.clear();
  for (int y = r; y < h - r; ++y) {
    for (int x = r; x < w - r; ++x) {
      if (box(x - r, y - r, x + r + 1, y + r + 1) == full) {
        level.source[level.Index(x, y)] = 1;
        level.sources.push_back(level.Index(x, y));
      }
    }
  }
  if (level.sources.empty()) return false;

  // Multi-source breadth-first search: every pixel learns a close source centre.
  level.nearest.assign(static_cast<size_t>(w) * h, -1);
  std::vector<int> queue(level.sources.begin(), level.sources.end());
  for (int s : level.sources) level.nearest[s] = s;
  for (size_t head = 0; head < queue.size(); ++head) {
    const int i = queue[head];
    const int x = i % w;
    const int y = i / w;
    const int neighbours[4][2] = {{x - 1, y}, {x + 1, y}, {x, y - 1}, {x, y + 1}};
    for (const auto& nb : neighbours) {
      if (nb[0] < 0 || nb[0] >= w || nb[1] < 0 || nb[1] >= h) continue;
      const int j = level.Index(nb[0], nb[1]);
      if (level.nearest[j] >= 0) continue;
      level.nearest[j] = level.nearest[i];
      queue.push_back(j);
    }
  }
  return true;
}

void ListHolePixels(Level& level) {
  level.hole_px.clear();
  for (int i = 0; i < level.w * level.h; ++i) {
    if (level.hole[i]) level.hole_px.push_back(i);
  }
}

Level FinestLevel(const InpaintRegion& region) {
  Level level;
  level.w = region.width();
  level.h = region.height();
  const size_t n = region.context.num_pixels();
  level.color.assign(3 * n, 0.0f);
  level.ctx.assign(n, 0);
  level.hole.assign(n, 0);
  for (size_t i = 0; i < n; ++i) {
    const float* rgb = region.color.data() + 3 * i;
    if (region.context.data()[i] != 0 && std::isfinite(rgb[0]) && std::isfinite(rgb[1]) &&
        std::isfinite(rgb[2])) {
      level.ctx[i] = 1;
      std::copy_n(rgb, 3, level.color.data() + 3 * i);
    }
    level.hole[i] = region.hole.data()[i] != 0;
  }
  ListHolePixels(level);
  return level;
}

// Halves a level: a coarse pixel is context when all its fine pixels are (colour = their mean),
// hole when any of them is.
Level Downsample(const Level& fine) {
  Level coarse;
  coarse.w = (fine.w + 1) / 2;
  coarse.h = (fine.h + 1) / 2;
  const size_t n = static_cast<size_t>(coarse.w) * coarse.h;
  coarse.color.assign(3 * n, 0.0f);
  coarse.ctx.assign(n, 0);
  coarse.hole.assign(n, 0);
  for (int y = 0; y < coarse.h; ++y) {
    for (int x = 0; x < coarse.w; ++x) {
      int count = 0;
      int num_ctx = 0;
      bool any_hole = false;
      float sum[3] = {0.0f, 0.0f, 0.0f};
      for (int fy = 2 * y; fy < std::min(2 * y + 2, fine.h); ++fy) {
        for (int fx = 2 * x; fx < std::min(2 * x + 2, fine.w); ++fx) {
          const int i = fine.Index(fx, fy);
          ++count;
          any_hole = any_hole || fine.hole[i];
          if (!fine.ctx[i]) continue;
          ++num_ctx;
          for (int c = 0; c < 3; ++c) sum[c] += fine.color[3 * i + c];
        }
      }
      const int j = coarse.Index(x, y);
      coarse.hole[j] = any_hole;
      if (num_ctx == count) {
        coarse.ctx[j] = 1;
        for (int c = 0; c < 3; ++c) coarse.color[3 * j + c] = sum[c] / static_cast<float>(count);
      }
    }
  }
  ListHolePixels(coarse);
  return coarse;
}

// The nearest-neighbour field of one level and its search.
class PatchMatcher {
 public:
  PatchMatcher(Level& level, int radius, Rng& rng)
      : level_(level),
        r_(radius),
        rng_(rng),
        nnf_(static_cast<size_t>(level.w) * level.h, -1),
        cost_(nnf_.size(), kInf),
        known_(level.ctx),
        inv_diag2_(1.0f / static_cast<float>(level.w * level.w + level.h * level.h)) {}

  std::vector<int>& nnf() { return nnf_; }
  const std::vector<int>& nnf() const { return nnf_; }

  // Onion peeling: hole pixels in order of distance from the context, each matched against the
  // known part of its patch (context and pixels filled before it) and given its source's centre.
  void InitByOnionPeel() {
    const int w = level_.w;
    const int h = level_.h;
    std::vector<int> order;
    order.reserve(level_.hole_px.size());
    std::vector<uint8_t> queued(level_.hole.size(), 0);
    for (int i : level_.hole_px) {
      const int x = i % w;
      const int y = i / w;
      bool touches_ctx = false;
      for (int dy = -1; dy <= 1 && !touches_ctx; ++dy) {
        for (int dx = -1; dx <= 1; ++dx) {
          const int nx = x + dx;
          const int ny = y + dy;
          if (nx >= 0 && nx < w && ny >= 0 && ny < h && level_.ctx[level_.Index(nx, ny)]) {
            touches_ctx = true;
            break;
          }
        }
      }
      if (touches_ctx) {
        queued[i] = 1;
        order.push_back(i);
      }
    }
    for (size_t head = 0; head < order.size(); ++head) {
      const int x = order[head] % w;
      const int y = order[head] / w;
      for (int dy = -1; dy <= 1; ++dy) {
        for (int dx = -1; dx <= 1; ++dx) {
          const int nx = x + dx;
          const int ny = y + dy;
          if (nx < 0 || nx >= w || ny < 0 || ny >= h) continue;
          const int j = level_.Index(nx, ny);
          if (!level_.hole[j] || queued[j]) continue;
          queued[j] = 1;
          order.push_back(j);
        }
      }
    }
    for (int i : level_.hole_px) {  // Hole pixels cut off from the context by unknown ones.
      if (!queued[i]) order.push_back(i);
    }

    for (int p : order) {
      const int x = p % w;
      const int y = p / w;
      const int count = KnownCount(p);
      Try(p, level_.nearest[p], count);
      for (int dy = -1; dy <= 1; ++dy) {
        for (int dx = -1; dx <= 1; ++dx) {
          const int nx = x + dx;
          const int ny = y + dy;
          if (nx < 0 || nx >= w || ny < 0 || ny >= h) continue;
          const int q = level_.Index(nx, ny);
          if (!level_.hole[q] || nnf_[q] < 0 || q == p) continue;
          TryShifted(p, nnf_[q], -dx, -dy, count);
        }
      }
      for (int k = 0; k < kInitRandomSamples; ++k) {
        Try(p, level_.sources[rng_.Uniform(static_cast<int>(level_.sources.size()))], count);
      }
      RandomSearch(p, count);
      std::copy_n(level_.color.data() + 3 * nnf_[p], 3, level_.color.data() + 3 * p);
      known_[p] = 1;
    }
  }

  // Initialises from the field of the next coarser level (offsets doubled).
  void InitFromCoarser(const Level& coarse, const std::vector<int>& coarse_nnf) {
    const int w = level_.w;
    for (int p : level_.hole_px) {
      const int x = p % w;
      const int y = p / w;
      const int cp = coarse.Index(x / 2, y / 2);
      int s = level_.nearest[p];
      if (coarse_nnf[cp] >= 0) {
        const int sx = x + 2 * (coarse_nnf[cp] % coarse.w - x / 2);
        const int sy = y + 2 * (coarse_nnf[cp] / coarse.w - y / 2);
        if (sx >= 0 && sx < w && sy >= 0 && sy < level_.h && level_.source[level_.Index(sx, sy)]) {
          s = level_.Index(sx, sy);
        }
      }
      nnf_[p] = s;
    }
    for (int p : level_.hole_px) known_[p] = 1;
    Vote();
  }

  // One EM iteration: refresh the costs for the current colours, one PatchMatch sweep
  // (propagation + random search; forward on even, backward on odd iterations), then vote.
  void Iterate(int iteration) {
    for (int p : level_.hole_px) {
      const int count = KnownCount(p);
      cost_[p] = Cost(p, nnf_[p], count, kInf);
    }
    const bool forward = iteration % 2 == 0;
    const int step = forward ? 1 : -1;
    const int n = static_cast<int>(level_.hole_px.size());
    for (int k = 0; k < n; ++k) {
      const int p = level_.hole_px[forward ? k : n - 1 - k];
      const int x = p % level_.w;
      const int y = p / level_.w;
      const int count = KnownCount(p);
      // Propagation from the neighbours visited before p in this sweep.
      const int qx = x - step;
      if (qx >= 0 && qx < level_.w) {
        const int q = level_.Index(qx, y);
        if (level_.hole[q]) TryShifted(p, nnf_[q], step, 0, count);
      }
      const int qy = y - step;
      if (qy >= 0 && qy < level_.h) {
        const int q = level_.Index(x, qy);
        if (level_.hole[q]) TryShifted(p, nnf_[q], 0, step, count);
      }
      RandomSearch(p, count);
    }
    Vote();
  }

 private:
  // Number of known pixels (context or filled hole) in the patch centred at p.
  int KnownCount(int p) const {
    const int x = p % level_.w;
    const int y = p / level_.w;
    int count = 0;
    for (int ty = std::max(0, y - r_); ty <= std::min(level_.h - 1, y + r_); ++ty) {
      for (int tx = std::max(0, x - r_); tx <= std::min(level_.w - 1, x + r_); ++tx) {
        count += known_[level_.Index(tx, ty)];
      }
    }
    return count;
  }

  // Mean squared colour difference over the known pixels of p's patch against the patch at
  // source s, plus the spatial preference; gives up (returns +inf) once it exceeds `bound`.
  float Cost(int p, int s, int count, float bound) const {
    const int w = level_.w;
    const int px = p % w;
    const int py = p / w;
    const int sx = s % w;
    const int sy = s / w;
    const float ddx = static_cast<float>(px - sx);
    const float ddy = static_cast<float>(py - sy);
    const float spatial = kSpatialWeight * (ddx * ddx + ddy * ddy) * inv_diag2_;
    if (count == 0) return spatial;
    const float scale = 1.0f / static_cast<float>(3 * count);
    const float ssd_bound = (bound - spatial) / scale;
    if (ssd_bound < 0.0f) return kInf;
    float ssd = 0.0f;
    const float* color = level_.color.data();
    for (int dy = -r_; dy <= r_; ++dy) {
      const int ty = py + dy;
      if (ty < 0 || ty >= level_.h) continue;
      const int t_row = ty * w;
      const int s_row = (sy + dy) * w;
      for (int dx = -r_; dx <= r_; ++dx) {
        const int tx = px + dx;
        if (tx < 0 || tx >= w) continue;
        const int t = t_row + tx;
        if (!known_[t]) continue;
        const float* a = color + 3 * t;
        const float* b = color + 3 * (s_row + sx + dx);
        const float d0 = a[0] - b[0];
        const float d1 = a[1] - b[1];
        const float d2 = a[2] - b[2];
        ssd += d0 * d0 + d1 * d1 + d2 * d2;
      }
      if (ssd > ssd_bound) return kInf;
    }
    return ssd * scale + spatial;
  }

  // Tries source s for p, keeping it when it beats the current match.
  void Try(int p, int s, int count) {
    if (s < 0 || s == nnf_[p]) return;
    const float c = Cost(p, s, count, cost_[p]);
    if (c < cost_[p] || nnf_[p] < 0) {
      nnf_[p] = s;
      cost_[p] = c;
    }
  }

  // Tries source s shifted by (dx, dy) when that is a source centre.
  void TryShifted(int p, int s, int dx, int dy, int count) {
    if (s < 0) return;
    const int sx = s % level_.w + dx;
    const int sy = s / level_.w + dy;
    if (sx < 0 || sx >= level_.w || sy < 0 || sy >= level_.h) return;
    const int shifted = level_.Index(sx, sy);
    if (level_.source[shifted]) Try(p, shifted, count);
  }

  // Random search around the current match with radii halving from the level's size.
  void RandomSearch(int p, int count) {
    for (int radius = std::max(level_.w, level_.h); radius >= 1; radius /= 2) {
      const int s = nnf_[p];
      const int sx = std::clamp(s % level_.w + rng_.Symmetric(radius), 0, level_.w - 1);
      const int sy = std::clamp(s / level_.w + rng_.Symmetric(radius), 0, level_.h - 1);
      const int candidate = level_.Index(sx, sy);
      if (level_.source[candidate]) Try(p, candidate, count);
    }
  }

  // Every hole pixel becomes the weighted mean of the source pixels that the hole patches
  // overlapping it map it to; weights exp(-cost / (2 sigma^2)), sigma^2 = the median cost.
  void Vote() {
    const int w = level_.w;
    const int h = level_.h;
    std::vector<float> weight(nnf_.size(), 0.0f);
    std::vector<float> costs;
    costs.reserve(level_.hole_px.size());
    for (int p : level_.hole_px) {
      if (std::isfinite(cost_[p])) costs.push_back(cost_[p]);
    }
    float sigma2 = 1e-4f;
    if (!costs.empty()) {
      auto mid = costs.begin() + static_cast<std::ptrdiff_t>(costs.size() / 2);
      std::nth_element(costs.begin(), mid, costs.end());
      sigma2 = std::max(*mid, 1e-5f);
    }
    for (int p : level_.hole_px) {
      weight[p] = std::isfinite(cost_[p]) ? std::exp(-cost_[p] / (2.0f * sigma2)) : 0.0f;
      weight[p] = std::max(weight[p], 1e-12f);
    }
    // Sources are context pixels only, so hole colours can be overwritten in place.
    for (int q : level_.hole_px) {
      const int qx = q % w;
      const int qy = q / w;
      double sum[3] = {0.0, 0.0, 0.0};
      double wsum = 0.0;
      for (int py = std::max(0, qy - r_); py <= std::min(h - 1, qy + r_); ++py) {
        for (int px = std::max(0, qx - r_); px <= std::min(w - 1, qx + r_); ++px) {
          const int p = level_.Index(px, py);
          if (!level_.hole[p] || nnf_[p] < 0) continue;
          const int src = nnf_[p] + (qy - py) * w + (qx - px);
          const float* rgb = level_.color.data() + 3 * src;
          const double wp = weight[p];
          for (int c = 0; c < 3; ++c) sum[c] += wp * rgb[c];
          wsum += wp;
        }
      }
      if (wsum <= 0.0) continue;
      for (int c = 0; c < 3; ++c) {
        level_.color[3 * q + c] = static_cast<float>(sum[c] / wsum);
      }
    }
  }

  Level& level_;
  const int r_;
  Rng& rng_;
  std::vector<int> nnf_;        // Source centre per hole pixel (-1 elsewhere).
  std::vector<float> cost_;     // Cost of the current match per hole pixel.
  std::vector<uint8_t> known_;  // Pixels whose colour the cost may read.
  const float inv_diag2_;
};

// Synthesizes the colour of one region's hole; returns false when the context holds no patch
// (of radius 1 at least) to copy from.
bool FillHoleColorByPatchMatch(InpaintRegion& region, uint64_t seed) {
  std::vector<Level> levels;
  levels.push_back(FinestLevel(region));
  if (levels[0].hole_px.empty()) return true;
  int radius = kPatchRadius;
  while (radius >= 1 && !FindSources(levels[0], radius)) --radius;
  if (radius < 1) return false;
  while (static_cast<int>(levels.size()) < kMaxLevels &&
         std::min(levels.back().w, levels.back().h) / 2 >= kMinLevelSidePx) {
    Level coarse = Downsample(levels.back());
    if (!FindSources(coarse, radius)) break;
    levels.push_back(std::move(coarse));
  }

  Rng rng(seed);
  std::vector<int> coarse_nnf;
  for (int l = static_cast<int>(levels.size()) - 1; l >= 0; --l) {
    Level& level = levels[static_cast<size_t>(l)];
    PatchMatcher matcher(level, radius, rng);
    const bool coarsest = l == static_cast<int>(levels.size()) - 1;
    if (coarsest) {
      matcher.InitByOnionPeel();
    } else {
      matcher.InitFromCoarser(levels[static_cast<size_t>(l) + 1], coarse_nnf);
    }
    const int iterations = coarsest ? kCoarsestIterations : kFinerIterations;
    for (int it = 0; it < iterations; ++it) matcher.Iterate(it);
    coarse_nnf = std::move(matcher.nnf());
  }

  const Level& finest = levels[0];
  for (int p : finest.hole_px) {
    for (int c = 0; c < 3; ++c) {
      region.color.data()[3 * static_cast<size_t>(p) + c] =
          std::clamp(finest.color[3 * static_cast<size_t>(p) + c], 0.0f, 1.0f);
    }
  }
  return true;
}

class ExemplarInpainter final : public Inpainter {
 public:
  explicit ExemplarInpainter(int seed) : seed_(seed) {}

  std::string_view name() const override { return "exemplar"; }

  void InpaintDepth(std::span<InpaintRegion> regions) const override {
    internal::FillHolesDepthByDiffusion(regions);
  }

  void InpaintColor(std::span<InpaintRegion> regions) const override {
    for (const InpaintRegion& region : regions) region.Check();
    ParallelFor(0, static_cast<int64_t>(regions.size()), [&](int64_t i) {
      InpaintRegion& region = regions[static_cast<size_t>(i)];
      // Each region has its own generator, so results do not depend on the thread count.
      const uint64_t seed = static_cast<uint64_t>(seed_) * 0x100000001B3ull +
                            static_cast<uint64_t>(i) * 0x9E3779B97F4A7C15ull;
      if (!FillHoleColorByPatchMatch(region, seed)) {
        spdlog::debug("exemplar inpaint: region {}x{} has no context patch; using diffusion",
                      region.width(), region.height());
        internal::FillHoleColorByDiffusion(region);
      }
    });
  }

 private:
  const int seed_;
};

}  // namespace

std::unique_ptr<Inpainter> MakeExemplarInpainter(const InpainterOptions& options) {
  options.Check();
  return std::make_unique<ExemplarInpainter>(options.seed);
}

}  // namespace eyelevel
