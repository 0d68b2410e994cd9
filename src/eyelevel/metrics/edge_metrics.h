// Quality of depth edges: how many of the predicted edge pixels lie near a true one (precision)
// and how many of the true ones have a predicted one near them (recall), within a tolerance, as
// in boundary-detection benchmarks (BSDS; Koch et al. 2018 for depth edges), here with the
// equirect conventions: columns wrap across the +-180 degree seam, rows clamp at the poles.
#pragma once

#include <cstdint>

#include "eyelevel/image/image.h"

namespace eyelevel {

// Counts for precision and recall; sums over images give the pooled numbers.
struct EdgeMatchSums {
  uint64_t predicted = 0, predicted_matched = 0;  // Predicted edge pixels, those near a true one.
  uint64_t truth = 0, truth_matched = 0;          // True edge pixels, those near a predicted one.

  void Add(const EdgeMatchSums& other);
  double precision() const;  // predicted_matched / predicted (0 without predictions).
  double recall() const;     // truth_matched / truth (0 without true edges).
  double f1() const;         // Harmonic mean (0 when both are 0).
};

// Matches the non-zero pixels of two masks of one size (one channel) within `tolerance_px`
// (Chebyshev distance: a (2 t + 1)^2 window). Throws Error on mismatched sizes or channels, or a
// negative tolerance.
EdgeMatchSums MatchEdges(const ImageU8& predicted, const ImageU8& truth, int tolerance_px);

}  // namespace eyelevel
