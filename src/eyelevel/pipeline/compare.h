// `eyelevel compare`: image quality of one image against a reference (PSNR, WS-PSNR, SSIM).
#pragma once

#include <cstddef>
#include <filesystem>
#include <optional>

#include "eyelevel/image/image.h"
#include "eyelevel/metrics/image_metrics.h"

namespace eyelevel {

struct CompareOptions {
  std::filesystem::path a;     // Image under test.
  std::filesystem::path b;     // Reference image, same size.
  std::filesystem::path mask;  // Optional: restrict the metrics to its non-zero pixels.
};

struct CompareResult {
  double psnr_db = 0.0;
  std::optional<double> ws_psnr_db;  // Only for 2:1 equirect images.
  double ssim = 0.0;
  size_t pixels = 0;      // Pixels the metrics were computed on.
  bool panorama = false;  // Both images are 2:1: WS-PSNR reported, SSIM wraps across the seam.
};

// Reads both images (converted to sRGB [0,1]) and scores a against b. Throws Error on missing
// files, different sizes or an empty mask.
CompareResult RunCompare(const CompareOptions& options);

// The image at `path` as RunCompare scores it: sRGB values clamped to [0, 1], as a display shows
// them. Throws Error when it cannot be read.
ImageF ReadDisplayImage(const std::filesystem::path& path);

// Scores `a` against `b` (same size, sRGB in [0, 1]) over the mask's pixels (all without one):
// PSNR, WS-PSNR for 2:1 panoramas, SSIM (wrapping across the seam of 2:1 panoramas); `pixels`
// counts the selected pixels. The sizes must match (checked).
CompareResult CompareImages(const ImageF& a, const ImageF& b, MetricMask mask = {});

}  // namespace eyelevel
