#include "eyelevel/ldi/ldi.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "eyelevel/geometry/sphere.h"
#include "eyelevel/util/threads.h"

namespace eyelevel {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();

std::string SampleName(const LdiSample& s, int32_t index) {
  return "sample " + std::to_string(index) + " (x " + std::to_string(s.x) + ", y " +
         std::to_string(s.y) + ", layer " + std::to_string(s.layer) + ")";
}

}  // namespace

Ldi::Ldi(int width, int height, ColorEncoding encoding)
    : width_(width), height_(height), encoding_(encoding) {
  if (width <= 0 || height <= 0 || width % 2 != 0) {
    throw Error("an LDI needs a positive size with an even width, got " + std::to_string(width) +
                "x" + std::to_string(height));
  }
}

Ldi Ldi::FromImage(const ImageF& color, ColorEncoding encoding, const DepthMap& depth,
                   const LabelMap& labels) {
  EL_CHECK_EQ(color.channels(), 3);
  EL_CHECK_EQ(depth.channels(), 1);
  EL_CHECK_EQ(color.width(), depth.width());
  EL_CHECK_EQ(color.height(), depth.height());
  if (!labels.empty()) {
    EL_CHECK_EQ(labels.width(), depth.width());
    EL_CHECK_EQ(labels.height(), depth.height());
  }
  Ldi ldi(depth.width(), depth.height(), encoding);
  const int w = ldi.width_, h = ldi.height_;
  ldi.num_layers_ = 1;
  ldi.samples_.resize(static_cast<size_t>(w) * h);
  ParallelFor(0, h, [&](int64_t row) {
    const int y = static_cast<int>(row);
    for (int x = 0; x < w; ++x) {
      LdiSample& s = ldi.samples_[static_cast<size_t>(y) * w + x];
      const float* c = color.pixel(x, y);
      s.rgb = {c[0], c[1], c[2]};
      const float d = depth.at(x, y);
      s.depth_m = std::isfinite(d) && d > 0.0f ? d : kInf;
      s.x = x;
      s.y = y;
      s.label = labels.empty() ? 0 : labels.at(x, y);
    }
  });
  // Connect every pixel to its four neighbours, sky only to sky.
  ParallelFor(0, h, [&](int64_t row) {
    const int y = static_cast<int>(row);
    for (int x = 0; x < w; ++x) {
      LdiSample& s = ldi.samples_[static_cast<size_t>(y) * w + x];
      for (int d = 0; d < kNumLinkDirs; ++d) {
        const auto [nx, ny] = ldi.Neighbor(x, y, static_cast<LinkDir>(d));
        const int32_t n = ny * w + nx;
        if (std::isfinite(s.depth_m) == std::isfinite(ldi.samples_[n].depth_m)) s.link[d] = n;
      }
    }
  });
  return ldi;
}

int32_t Ldi::AddSample(LdiSample sample) {
  EL_CHECK(sample.x >= 0 && sample.x < width_ && sample.y >= 0 && sample.y < height_);
  if (samples_.size() >= static_cast<size_t>(std::numeric_limits<int32_t>::max())) {
    throw Error("LDI too large: more than 2^31 samples");
  }
  sample.link = {kNoSample, kNoSample, kNoSample, kNoSample};
  num_layers_ = std::max(num_layers_, sample.layer + 1);
  samples_.push_back(sample);
  return static_cast<int32_t>(samples_.size() - 1);
}

std::pair<int, int> Ldi::Neighbor(int x, int y, LinkDir dir) const {
  switch (dir) {
    case kLinkRight:
      return {x + 1 == width_ ? 0 : x + 1, y};
    case kLinkLeft:
      return {x == 0 ? width_ - 1 : x - 1, y};
    case kLinkUp:
      if (y == 0) return {WrapColumn(x + width_ / 2, width_), 0};
      return {x, y - 1};
    case kLinkDown:
      if (y == height_ - 1) return {WrapColumn(x + width_ / 2, width_), y};
      return {x, y + 1};
  }
  EL_UNREACHABLE();
}

LinkDir Ldi::BackDir(int y, LinkDir dir) const {
  // Over a pole the way back is the same direction: up from row 0 lands on row 0 again.
  if ((dir == kLinkUp && y == 0) || (dir == kLinkDown && y == height_ - 1)) return dir;
  return OppositeLinkDir(dir);
}

void Ldi::Link(int32_t a, LinkDir dir, int32_t b) {
  LdiSample& sa = samples_[a];
  LdiSample& sb = samples_[b];
  const auto [nx, ny] = Neighbor(sa.x, sa.y, dir);
  EL_CHECK(sb.x == nx && sb.y == ny);
  Unlink(a, dir);
  const LinkDir back = BackDir(sa.y, dir);
  Unlink(b, back);
  sa.link[dir] = b;
  sb.link[back] = a;
}

void Ldi::Unlink(int32_t a, LinkDir dir) {
  LdiSample& sa = samples_[a];
  const int32_t b = sa.link[dir];
  if (b == kNoSample) return;
  samples_[b].link[BackDir(sa.y, dir)] = kNoSample;
  sa.link[dir] = kNoSample;
}

void Ldi::CutLinks(const ImageU8& cuts) {
  EL_CHECK_EQ(cuts.width(), width_);
  EL_CHECK_EQ(cuts.height(), height_);
  for (int y = 0; y < height_; ++y) {
    for (int x = 0; x < width_; ++x) {
      const uint8_t bits = cuts.at(x, y);
      if (bits == 0) continue;
      for (int d = 0; d < kNumLinkDirs; ++d) {
        if (bits & LinkBit(static_cast<LinkDir>(d))) {
          Unlink(y * width_ + x, static_cast<LinkDir>(d));
        }
      }
    }
  }
}

void Ldi::Validate() const {
  const size_t base = static_cast<size_t>(width_) * height_;
  if (samples_.size() < base) throw Error("LDI has fewer samples than pixels");
  for (size_t i = 0; i < samples_.size(); ++i) {
    const LdiSample& s = samples_[i];
    const int32_t index = static_cast<int32_t>(i);
    if (i < base && (s.layer != 0 || static_cast<size_t>(s.y) * width_ + s.x != i)) {
      throw Error(SampleName(s, index) + " breaks the layer-0 row-major order");
    }
    if (i >= base && s.layer == 0) throw Error(SampleName(s, index) + " repeats layer 0");
    for (int d = 0; d < kNumLinkDirs; ++d) {
      const int32_t n = s.link[d];
      if (n == kNoSample) continue;
      if (n < 0 || static_cast<size_t>(n) >= samples_.size()) {
        throw Error(SampleName(s, index) + " links to a missing sample");
      }
      const auto [nx, ny] = Neighbor(s.x, s.y, static_cast<LinkDir>(d));
      const LdiSample& t = samples_[n];
      if (t.x != nx || t.y != ny) {
        throw Error(SampleName(s, index) + " links to a non-adjacent " + SampleName(t, n));
      }
      if (t.link[BackDir(s.y, static_cast<LinkDir>(d))] != index) {
        throw Error(SampleName(s, index) + " links to " + SampleName(t, n) +
                    ", which does not link back");
      }
    }
  }
}

void Ldi::Canonicalize() {
  const size_t base = static_cast<size_t>(width_) * height_;
  std::vector<int32_t> order(samples_.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int32_t>(i);
  std::stable_sort(order.begin() + base, order.end(), [&](int32_t a, int32_t b) {
    const LdiSample &sa = samples_[a], &sb = samples_[b];
    if (sa.layer != sb.layer) return sa.layer < sb.layer;
    if (sa.y != sb.y) return sa.y < sb.y;
    return sa.x < sb.x;
  });
  std::vector<int32_t> new_index(samples_.size());
  for (size_t i = 0; i < order.size(); ++i) new_index[order[i]] = static_cast<int32_t>(i);
  std::vector<LdiSample> sorted(samples_.size());
  for (size_t i = 0; i < order.size(); ++i) {
    sorted[i] = samples_[order[i]];
    for (int32_t& l : sorted[i].link) {
      if (l != kNoSample) l = new_index[l];
    }
  }
  samples_ = std::move(sorted);
}

Ldi::PixelIndex Ldi::BuildPixelIndex() const {
  PixelIndex index;
  const size_t pixels = static_cast<size_t>(width_) * height_;
  index.offsets.assign(pixels + 1, 0);
  for (const LdiSample& s : samples_) ++index.offsets[static_cast<size_t>(s.y) * width_ + s.x + 1];
  for (size_t p = 0; p < pixels; ++p) index.offsets[p + 1] += index.offsets[p];
  index.samples.resize(samples_.size());
  std::vector<int32_t> fill(index.offsets.begin(), index.offsets.end() - 1);
  for (size_t i = 0; i < samples_.size(); ++i) {
    const LdiSample& s = samples_[i];
    index.samples[fill[static_cast<size_t>(s.y) * width_ + s.x]++] = static_cast<int32_t>(i);
  }
  return index;
}

}  // namespace eyelevel
