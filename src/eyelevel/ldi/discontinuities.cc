#include "eyelevel/ldi/discontinuities.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <numeric>
#include <string>
#include <utility>
#include <vector>

#include "eyelevel/geometry/sphere.h"
#include "eyelevel/util/error.h"
#include "eyelevel/util/threads.h"

namespace eyelevel {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();

// ---------------------------------------------------------------------------------------------
// Bilateral median with a selection network.
//
// A window has n = (2r + 1)^2 values (n odd); k of them are accepted (finite and within the
// range of the centre). The rejected ones are replaced by a = floor(n/2) - floor(k/2) copies of
// -inf and n - k - a copies of +inf, so that element floor(n/2) of the sorted window is the
// accepted values' upper median (element floor(k/2)). The sort is Batcher's odd-even merge sort
// restricted to n wires and pruned to the comparators that reach the middle output; it runs on
// kLanes neighbouring pixels at once without branches.

constexpr int kLanes = 4;
// kLanes floats (and their comparison masks) processed together: GCC / Clang vector extension,
// SSE on x86-64.
typedef float Lanes __attribute__((vector_size(kLanes * sizeof(float))));
typedef int32_t LaneInts __attribute__((vector_size(kLanes * sizeof(int32_t))));
// Windows larger than this (radius > 5) use nth_element instead of the network.
constexpr int kMaxNetworkWires = 121;

struct MedianNetwork {
  int wires = 0;
  std::vector<std::pair<uint8_t, uint8_t>> comparators;  // (low, high) wire pairs, in order.
};

MedianNetwork BuildMedianNetwork(int n) {
  int m = 1;
  while (m < n) m *= 2;
  // Batcher's network on m wires; wires >= n would hold +inf, so comparators touching them are
  // no-ops and are left out.
  std::vector<std::pair<uint8_t, uint8_t>> all;
  for (int p = 1; p < m; p *= 2) {
    for (int k = p; k >= 1; k /= 2) {
      for (int j = k % p; j + k < m; j += 2 * k) {
        for (int i = 0; i < std::min(k, m - j - k); ++i) {
          if ((i + j) / (2 * p) == (i + j + k) / (2 * p) && i + j + k < n) {
            all.emplace_back(static_cast<uint8_t>(i + j), static_cast<uint8_t>(i + j + k));
          }
        }
      }
    }
  }
  // Keep only the comparators whose outputs the middle wire depends on.
  std::vector<bool> needed(n, false);
  needed[n / 2] = true;
  std::vector<std::pair<uint8_t, uint8_t>> kept;
  for (auto it = all.rbegin(); it != all.rend(); ++it) {
    if (needed[it->first] || needed[it->second]) {
      needed[it->first] = needed[it->second] = true;
      kept.push_back(*it);
    }
  }
  MedianNetwork net;
  net.wires = n;
  net.comparators.assign(kept.rbegin(), kept.rend());
  return net;
}

Lanes LoadLanes(const float* p) {
  Lanes v;
  std::memcpy(&v, p, sizeof(v));
  return v;
}

// Bilateral median of one row, network path. `rows[dy]` points at the padded row of y + dy - r
// (clamped), whose element x + dx is the depth at column x + dx - r (wrapped).
void BilateralMedianRowNetwork(const MedianNetwork& net, const std::vector<const float*>& rows,
                               int width, int radius, float range, const float* center_row,
                               float* out_row, std::vector<Lanes>& buf) {
  const int n = net.wires;
  const int window = 2 * radius + 1;
  const Lanes minus_inf = Lanes{} - kInf, plus_inf = Lanes{} + kInf;
  for (int x0 = 0; x0 < width; x0 += kLanes) {
    const Lanes c = LoadLanes(center_row + x0 + radius);
    const Lanes tol = range * c;
    // Count the accepted values (a true comparison is -1).
    LaneInts accepted{};
    for (int dy = 0; dy < window; ++dy) {
      for (int dx = 0; dx < window; ++dx) {
        const Lanes v = LoadLanes(rows[dy] + x0 + dx);
        accepted -= (v - c <= tol) & (c - v <= tol);  // False for NaN and inf.
      }
    }
    // Replace the rejected values: the first `low` of them by -inf, the rest by +inf.
    const LaneInts low = n / 2 - (accepted >> 1);
    LaneInts rejected{};
    int s = 0;
    for (int dy = 0; dy < window; ++dy) {
      for (int dx = 0; dx < window; ++dx, ++s) {
        const Lanes v = LoadLanes(rows[dy] + x0 + dx);
        const LaneInts ok = (v - c <= tol) & (c - v <= tol);
        rejected -= ~ok;
        buf[s] = ok ? v : (rejected <= low ? minus_inf : plus_inf);
      }
    }
    for (const auto& [i, j] : net.comparators) {
      const Lanes a = buf[i], b = buf[j];
      buf[i] = a < b ? a : b;
      buf[j] = a < b ? b : a;
    }
    for (int l = 0; l < kLanes && x0 + l < width; ++l) {
      const float centre = center_row[x0 + l + radius];
      out_row[x0 + l] = std::isfinite(centre) ? buf[n / 2][l] : centre;
    }
  }
}

// Bilateral median of one row with nth_element, for large windows (same padded layout).
void BilateralMedianRowSelect(const std::vector<const float*>& rows, int width, int radius,
                              float range, const float* center_row, float* out_row,
                              std::vector<float>& buf) {
  const int window = 2 * radius + 1;
  for (int x = 0; x < width; ++x) {
    const float c = center_row[x + radius];
    if (!std::isfinite(c)) {
      out_row[x] = c;
      continue;
    }
    const float tol = range * c;
    size_t k = 0;
    for (int dy = 0; dy < window; ++dy) {
      for (int dx = 0; dx < window; ++dx) {
        const float v = rows[dy][x + dx];
        if (v - c <= tol && c - v <= tol) buf[k++] = v;
      }
    }
    std::nth_element(buf.begin(), buf.begin() + static_cast<std::ptrdiff_t>(k / 2),
                     buf.begin() + static_cast<std::ptrdiff_t>(k));
    out_row[x] = buf[k / 2];
  }
}

// Upper median (element floor(n / 2) of the sorted values) of `values`, which is reordered.
float UpperMedian(std::vector<float>& values) {
  EL_CHECK(!values.empty());
  const auto mid = values.begin() + static_cast<std::ptrdiff_t>(values.size() / 2);
  std::nth_element(values.begin(), mid, values.end());
  return *mid;
}

// Union-find over pixel indices with path halving; parents are pixel indices.
int32_t FindRoot(std::vector<int32_t>& parent, int32_t p) {
  while (parent[p] != p) {
    parent[p] = parent[parent[p]];
    p = parent[p];
  }
  return p;
}

void Union(std::vector<int32_t>& parent, int32_t a, int32_t b) {
  a = FindRoot(parent, a);
  b = FindRoot(parent, b);
  if (a == b) return;
  // The smaller index becomes the root, so roots do not depend on the order of unions.
  if (a < b) {
    parent[b] = a;
  } else {
    parent[a] = b;
  }
}

// Pixel index of the in-image neighbour of (x, y) in direction d, or -1 when the link crosses a
// pole (such links are never discontinuities).
inline int32_t Neighbour(int x, int y, LinkDir d, int width, int height) {
  switch (d) {
    case kLinkRight:
      return y * width + (x + 1 == width ? 0 : x + 1);
    case kLinkLeft:
      return y * width + (x == 0 ? width - 1 : x - 1);
    case kLinkUp:
      return y > 0 ? (y - 1) * width + x : -1;
    case kLinkDown:
      return y + 1 < height ? (y + 1) * width + x : -1;
  }
  return -1;
}

constexpr std::array<LinkDir, kNumLinkDirs> kAllDirs = {kLinkRight, kLinkLeft, kLinkUp, kLinkDown};

// The disparity tests of FindDiscontinuities, thresholds converted once. Disparities are 1/depth
// of finite pixels (> 0).
struct JumpTest {
  float relative = 0.0f;
  float absolute = 0.0f;

  // True when p (disparity `near`) is the foreground of a discontinuity with disparity `far`:
  // near > far, and the jump exceeds both thresholds.
  bool IsForegroundJump(float near, float far) const {
    const float jump = near - far;
    return jump > relative * near && jump > absolute;
  }
  // True when two disparities are within the relative ratio (edge linking).
  bool SimilarDisparity(float a, float b) const {
    return std::fabs(a - b) <= relative * std::max(a, b);
  }
};

void CheckFinite(double value, const char* name) {
  if (!std::isfinite(value)) {
    throw Error(std::string("discontinuity option ") + name + " must be finite, got " +
                std::to_string(value));
  }
}

}  // namespace

void DiscontinuityOptions::Check() const {
  CheckFinite(min_disparity_jump, "min_disparity_jump");
  CheckFinite(min_disparity_abs, "min_disparity_abs");
  CheckFinite(median_range, "median_range");
  if (min_disparity_jump < 0.0 || min_disparity_jump >= 1.0) {
    throw Error("discontinuity option min_disparity_jump must be in [0, 1), got " +
                std::to_string(min_disparity_jump));
  }
  CheckFinite(boundary_threshold, "boundary_threshold");
  if (boundary_threshold <= 0.0 || boundary_threshold > 1.0) {
    throw Error("discontinuity option boundary_threshold must be in (0, 1], got " +
                std::to_string(boundary_threshold));
  }
  CheckFinite(unguided_disparity_jump, "unguided_disparity_jump");
  if (unguided_disparity_jump < 0.0 || unguided_disparity_jump >= 1.0) {
    throw Error("discontinuity option unguided_disparity_jump must be in [0, 1), got " +
                std::to_string(unguided_disparity_jump));
  }
  if (min_disparity_abs < 0.0) {
    throw Error("discontinuity option min_disparity_abs must be >= 0 (1/m), got " +
                std::to_string(min_disparity_abs));
  }
  if (min_edge_px < 1) {
    throw Error("discontinuity option min_edge_px must be >= 1, got " +
                std::to_string(min_edge_px));
  }
  if (median_radius_px < 0 || median_radius_px > 32) {
    throw Error("discontinuity option median_radius_px must be in [0, 32], got " +
                std::to_string(median_radius_px));
  }
  if (median_range < 0.0) {
    throw Error("discontinuity option median_range must be >= 0, got " +
                std::to_string(median_range));
  }
}

DepthMap BilateralMedian(const DepthMap& depth, int radius, double range) {
  if (depth.channels() != 1) {
    throw Error("bilateral median: depth must have 1 channel, got " +
                std::to_string(depth.channels()));
  }
  if (radius < 0) {
    throw Error("bilateral median: radius must be >= 0, got " + std::to_string(radius));
  }
  if (!(range >= 0.0) || !std::isfinite(range)) {
    throw Error("bilateral median: range must be finite and >= 0, got " + std::to_string(range));
  }
  if (radius == 0 || depth.empty()) return depth;
  const int w = depth.width(), h = depth.height();
  const int window = 2 * radius + 1;
  const float range_f = static_cast<float>(range);

  // Rows padded with `radius` wrapped columns on each side (and kLanes spare ones on the right),
  // so every window row is contiguous.
  const int padded_w = w + 2 * radius + kLanes;
  std::vector<float> padded(static_cast<size_t>(padded_w) * h);
  ParallelFor(
      0, h,
      [&](int64_t y) {
        const float* src = depth.pixel(0, static_cast<int>(y));
        float* dst = padded.data() + y * padded_w;
        for (int i = 0; i < padded_w; ++i) dst[i] = src[WrapColumn(i - radius, w)];
      },
      16);

  const bool use_network = window * window <= kMaxNetworkWires;
  const MedianNetwork net = use_network ? BuildMedianNetwork(window * window) : MedianNetwork{};
  DepthMap out(w, h, 1);
  ParallelFor(
      0, h,
      [&](int64_t row) {
        const int y = static_cast<int>(row);
        std::vector<const float*> rows(window);
        for (int dy = -radius; dy <= radius; ++dy) {
          rows[dy + radius] =
              padded.data() + static_cast<size_t>(std::clamp(y + dy, 0, h - 1)) * padded_w;
        }
        const float* center_row = rows[radius];
        if (use_network) {
          std::vector<Lanes> buf(static_cast<size_t>(window) * window);
          BilateralMedianRowNetwork(net, rows, w, radius, range_f, center_row, out.pixel(0, y),
                                    buf);
        } else {
          std::vector<float> buf(static_cast<size_t>(window) * window);
          BilateralMedianRowSelect(rows, w, radius, range_f, center_row, out.pixel(0, y), buf);
        }
      },
      8);
  return out;
}

Discontinuities FindDiscontinuities(const DepthMap& depth, const LabelMap* labels,
                                    const ImageU16* instances, const DiscontinuityOptions& options,
                                    const ImageF* boundary) {
  options.Check();
  if (depth.empty()) throw Error("discontinuities: depth map is empty");
  if (depth.channels() != 1) {
    throw Error("discontinuities: depth must have 1 channel, got " +
                std::to_string(depth.channels()));
  }
  const int w = depth.width(), h = depth.height();
  if (w % 2 != 0) {
    throw Error("discontinuities: depth width must be even (pole links), got " + std::to_string(w));
  }
  const auto size_text = [](const auto& image) {
    return std::to_string(image.width()) + "x" + std::to_string(image.height()) + "x" +
           std::to_string(image.channels());
  };
  const bool have_labels = labels != nullptr && !labels->empty();
  const bool have_instances = instances != nullptr && !instances->empty();
  if (have_labels && (labels->width() != w || labels->height() != h || labels->channels() != 1)) {
    throw Error("discontinuities: label map is " + size_text(*labels) + " but depth is " +
                size_text(depth));
  }
  if (have_instances &&
      (instances->width() != w || instances->height() != h || instances->channels() != 1)) {
    throw Error("discontinuities: instance map is " + size_text(*instances) + " but depth is " +
                size_text(depth));
  }
  const bool have_boundary = boundary != nullptr && !boundary->empty();
  if (have_boundary &&
      (boundary->width() != w || boundary->height() != h || boundary->channels() != 1)) {
    throw Error("discontinuities: boundary map is " + size_text(*boundary) + " but depth is " +
                size_text(depth));
  }
  for (const float d : depth.values()) {
    if (std::isfinite(d) && !(d > 0.0f)) {
      throw Error("discontinuities: depth has a non-positive finite value " + std::to_string(d) +
                  " (invalid / sky must be NaN or +inf)");
    }
  }
  // Semantic guidance needs labels; instances refine it. Without labels: depth only.
  const bool semantic = options.use_semantics && have_labels;
  const uint8_t* label_data = semantic ? labels->data() : nullptr;
  const uint16_t* instance_data = semantic && have_instances ? instances->data() : nullptr;
  const float* boundary_data = semantic && have_boundary ? boundary->data() : nullptr;
  const float boundary_threshold = static_cast<float>(options.boundary_threshold);

  Discontinuities result;
  // Sharpen depth (bilateral median keeps steps, removes spikes).
  result.depth = options.median_radius_px > 0
                     ? BilateralMedian(depth, options.median_radius_px, options.median_range)
                     : depth;
  const float* d = result.depth.data();
  const JumpTest test{static_cast<float>(options.min_disparity_jump),
                      static_cast<float>(options.min_disparity_abs)};
  // Jumps this large are occlusions whatever the labels say (0 = semantic test always applies).
  const JumpTest unguided{options.unguided_disparity_jump > 0.0
                              ? static_cast<float>(options.unguided_disparity_jump)
                              : 2.0f,
                          static_cast<float>(options.min_disparity_abs)};
  const size_t n = result.depth.num_pixels();

  // Disparities (1/m, 0 for sky), one division per pixel.
  std::vector<float> disparity(n);
  ParallelFor(
      0, h,
      [&](int64_t row) {
        for (size_t p = static_cast<size_t>(row) * w, end = p + w; p < end; ++p) {
          disparity[p] = std::isfinite(d[p]) ? 1.0f / d[p] : 0.0f;
        }
      },
      16);
  const float* disp = disparity.data();

  // Candidate pairs: fg_dirs[p] has LinkBit(dir) when the pair (p, neighbour in dir) is a
  // discontinuity and p is its foreground (nearer, or the finite side next to sky).
  std::vector<uint8_t> fg_dirs(n, 0);
  ParallelFor(
      0, h,
      [&](int64_t row) {
        const int y = static_cast<int>(row);
        const int32_t row_start = y * w;
        // Is the pair (p, q) a discontinuity with p as its foreground? Sky behind a finite pixel
        // always is, without a semantic test.
        const auto foreground = [&](int32_t p, int32_t q) {
          const float pp = disp[p], pq = disp[q];
          return pq == 0.0f || unguided.IsForegroundJump(pp, pq) ||
                 (test.IsForegroundJump(pp, pq) &&
                  (label_data == nullptr || label_data[p] != label_data[q] ||
                   (instance_data != nullptr && instance_data[p] != instance_data[q]) ||
                   (boundary_data != nullptr && (boundary_data[p] >= boundary_threshold ||
                                                 boundary_data[q] >= boundary_threshold))));
        };
        for (int x = 0; x < w; ++x) {
          const int32_t p = row_start + x;
          if (disp[p] == 0.0f) continue;
          const int32_t right = row_start + (x + 1 == w ? 0 : x + 1);
          const int32_t left = row_start + (x == 0 ? w - 1 : x - 1);
          uint8_t bits = 0;
          if (foreground(p, right)) bits |= LinkBit(kLinkRight);
          if (foreground(p, left)) bits |= LinkBit(kLinkLeft);
          if (y > 0 && foreground(p, p - w)) bits |= LinkBit(kLinkUp);
          if (y + 1 < h && foreground(p, p + w)) bits |= LinkBit(kLinkDown);
          fg_dirs[p] = bits;
        }
      },
      8);

  // Link edge pixels into edges: 8-connected components, wrapping across the seam, joining two
  // pixels only when their depths are alike, so edges never merge across a discontinuity.
  std::vector<int32_t> parent(n);
  std::iota(parent.begin(), parent.end(), 0);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const int32_t p = y * w + x;
      if (fg_dirs[p] == 0) continue;
      const int xr = x + 1 == w ? 0 : x + 1;
      const int xl = x == 0 ? w - 1 : x - 1;
      const auto link = [&](int32_t q) {
        if (fg_dirs[q] != 0 && test.SimilarDisparity(disp[p], disp[q])) Union(parent, p, q);
      };
      link(y * w + xr);
      if (y + 1 < h) {
        const int32_t below = (y + 1) * w;
        link(below + xl);
        link(below + x);
        link(below + xr);
      }
    }
  }

  // Components in order of their first pixel. Roots are the smallest index of their component
  // and parents precede children, so one ascending pass relabels parent[p] to -1 - component
  // (0 for non-edge pixels), then flips the sign.
  std::vector<int32_t>& component = parent;
  std::vector<int32_t> sizes;
  for (size_t i = 0; i < n; ++i) {
    const int32_t p = static_cast<int32_t>(i);
    if (fg_dirs[p] == 0) {
      component[p] = 0;  // Becomes -1 below.
      continue;
    }
    const int32_t q = parent[p];
    if (q == p) {
      component[p] = -1 - static_cast<int32_t>(sizes.size());
      sizes.push_back(0);
    } else {
      component[p] = component[q];  // Already relabelled.
    }
    ++sizes[-1 - component[p]];
  }
  for (int32_t& c : component) c = -1 - c;  // Component index, or -1 for non-edge pixels.
  // Drop short edges.
  std::vector<int32_t> kept_index(sizes.size(), -1);
  std::vector<DepthEdge> edges;
  for (size_t c = 0; c < sizes.size(); ++c) {
    if (sizes[c] >= options.min_edge_px) {
      kept_index[c] = static_cast<int32_t>(edges.size());
      edges.emplace_back().pixels.reserve(static_cast<size_t>(sizes[c]));
    }
  }
  for (size_t i = 0; i < n; ++i) {
    if (component[i] < 0) continue;
    const int32_t e = kept_index[component[i]];
    component[i] = e;  // From here on: kept edge index (before sorting), or -1.
    if (e >= 0) edges[e].pixels.push_back(static_cast<int32_t>(i));
  }

  // Foreground / background depths: medians over the edge pixels and over the far sides of their
  // cut pairs (sky = +inf).
  std::vector<float> scratch;
  std::vector<double> parallax(edges.size());
  for (size_t e = 0; e < edges.size(); ++e) {
    DepthEdge& edge = edges[e];
    scratch.clear();
    for (const int32_t p : edge.pixels) scratch.push_back(d[p]);
    edge.foreground_depth_m = UpperMedian(scratch);
    scratch.clear();
    for (const int32_t p : edge.pixels) {
      const int x = p % w, y = p / w;
      for (const LinkDir dir : kAllDirs) {
        if ((fg_dirs[p] & LinkBit(dir)) == 0) continue;
        const float dq = d[Neighbour(x, y, dir, w, h)];
        scratch.push_back(std::isfinite(dq) ? dq : kInf);
      }
    }
    edge.background_depth_m = UpperMedian(scratch);
    parallax[e] = 1.0 / edge.foreground_depth_m -
                  (std::isfinite(edge.background_depth_m) ? 1.0 / edge.background_depth_m : 0.0);
  }

  // Sort by decreasing parallax, ties by first pixel; renumber.
  std::vector<int32_t> order(edges.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](int32_t a, int32_t b) {
    if (parallax[a] != parallax[b]) return parallax[a] > parallax[b];
    return edges[a].pixels.front() < edges[b].pixels.front();
  });
  std::vector<int32_t> new_index(edges.size());
  result.edges.reserve(edges.size());
  for (size_t i = 0; i < order.size(); ++i) {
    new_index[order[i]] = static_cast<int32_t>(i);
    result.edges.push_back(std::move(edges[order[i]]));
  }

  // Edge ids and symmetric cuts: a link is cut when its foreground end is in a kept edge.
  result.edge_id = Image<int32_t>(w, h, 1, -1);
  result.cuts = ImageU8(w, h, 1, 0);
  int32_t* edge_id = result.edge_id.data();
  uint8_t* cuts = result.cuts.data();
  ParallelFor(
      0, h,
      [&](int64_t row) {
        const int y = static_cast<int>(row);
        for (int x = 0; x < w; ++x) {
          const int32_t p = y * w + x;
          const int32_t right = y * w + (x + 1 == w ? 0 : x + 1);
          const int32_t left = y * w + (x == 0 ? w - 1 : x - 1);
          const int32_t up = y > 0 ? p - w : p, down = y + 1 < h ? p + w : p;
          // Most pixels are far from any edge.
          if ((fg_dirs[p] | fg_dirs[right] | fg_dirs[left] | fg_dirs[up] | fg_dirs[down]) == 0) {
            continue;
          }
          if (component[p] >= 0) edge_id[p] = new_index[component[p]];
          // Link p -> q in direction `dir` is cut when either end is a kept foreground of it.
          const auto cut = [&](int32_t q, LinkDir dir) {
            return (component[p] >= 0 && (fg_dirs[p] & LinkBit(dir)) != 0) ||
                   (component[q] >= 0 && (fg_dirs[q] & LinkBit(OppositeLinkDir(dir))) != 0);
          };
          uint8_t bits = 0;
          if (cut(right, kLinkRight)) bits |= LinkBit(kLinkRight);
          if (cut(left, kLinkLeft)) bits |= LinkBit(kLinkLeft);
          if (y > 0 && cut(up, kLinkUp)) bits |= LinkBit(kLinkUp);
          if (y + 1 < h && cut(down, kLinkDown)) bits |= LinkBit(kLinkDown);
          cuts[p] = bits;
        }
      },
      8);
  return result;
}

}  // namespace eyelevel
