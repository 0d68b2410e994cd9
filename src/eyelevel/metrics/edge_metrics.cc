#include "eyelevel/metrics/edge_metrics.h"

#include <algorithm>
#include <string>
#include <vector>

#include "eyelevel/util/error.h"

namespace eyelevel {
namespace {

// Dilates a mask by a (2 t + 1)^2 window (separable: rows wrap, columns clamp).
std::vector<uint8_t> Dilate(const ImageU8& mask, int t) {
  const int w = mask.width(), h = mask.height();
  std::vector<uint8_t> rows(static_cast<size_t>(w) * h, 0), out(rows.size(), 0);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      if (!mask.at(x, y)) continue;
      for (int dx = -std::min(t, w / 2); dx <= std::min(t, w / 2); ++dx) {
        rows[static_cast<size_t>(y) * w + ((x + dx) % w + w) % w] = 1;
      }
    }
  }
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      if (!rows[static_cast<size_t>(y) * w + x]) continue;
      for (int yy = std::max(0, y - t); yy <= std::min(h - 1, y + t); ++yy) {
        out[static_cast<size_t>(yy) * w + x] = 1;
      }
    }
  }
  return out;
}

}  // namespace

void EdgeMatchSums::Add(const EdgeMatchSums& o) {
  predicted += o.predicted;
  predicted_matched += o.predicted_matched;
  truth += o.truth;
  truth_matched += o.truth_matched;
}

double EdgeMatchSums::precision() const {
  return predicted > 0 ? static_cast<double>(predicted_matched) / static_cast<double>(predicted)
                       : 0.0;
}

double EdgeMatchSums::recall() const {
  return truth > 0 ? static_cast<double>(truth_matched) / static_cast<double>(truth) : 0.0;
}

double EdgeMatchSums::f1() const {
  const double p = precision(), r = recall();
  return p + r > 0.0 ? 2.0 * p * r / (p + r) : 0.0;
}

EdgeMatchSums MatchEdges(const ImageU8& predicted, const ImageU8& truth, int tolerance_px) {
  if (tolerance_px < 0) throw Error("edge matching: the tolerance must be >= 0 pixels");
  if (predicted.channels() != 1 || truth.channels() != 1 || predicted.width() != truth.width() ||
      predicted.height() != truth.height()) {
    throw Error("edge matching: the edge masks must be one-channel images of one size");
  }
  const std::vector<uint8_t> near_truth = Dilate(truth, tolerance_px);
  const std::vector<uint8_t> near_predicted = Dilate(predicted, tolerance_px);
  EdgeMatchSums s;
  for (size_t i = 0; i < predicted.num_pixels(); ++i) {
    if (predicted.data()[i]) {
      ++s.predicted;
      s.predicted_matched += near_truth[i];
    }
    if (truth.data()[i]) {
      ++s.truth;
      s.truth_matched += near_predicted[i];
    }
  }
  return s;
}

}  // namespace eyelevel
