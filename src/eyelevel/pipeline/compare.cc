#include "eyelevel/pipeline/compare.h"

#include <algorithm>
#include <cstdint>

#include "eyelevel/image/io.h"
#include "eyelevel/metrics/image_metrics.h"
#include "eyelevel/util/error.h"
#include "eyelevel/util/fs.h"

namespace eyelevel {

ImageF ReadDisplayImage(const std::filesystem::path& path) {
  ImageF rgb = ConvertEncoding(ReadColor(path), ColorEncoding::kSrgb).rgb;
  for (float& v : rgb.values()) v = std::clamp(v, 0.0f, 1.0f);
  return rgb;
}

CompareResult CompareImages(const ImageF& a, const ImageF& b, MetricMask mask) {
  EL_CHECK(a.SameShape(b));
  CompareResult result;
  result.pixels = a.num_pixels();
  if (mask.mask) {
    result.pixels = 0;
    for (uint8_t m : mask.mask->values()) result.pixels += m != 0;
  }
  result.panorama = a.width() == 2 * a.height();
  result.psnr_db = Psnr(a, b, mask);
  if (result.panorama) result.ws_psnr_db = WsPsnr(a, b, mask);
  SsimOptions ssim;
  ssim.wrap_columns = result.panorama;
  result.ssim = Ssim(a, b, mask, ssim);
  return result;
}

CompareResult RunCompare(const CompareOptions& options) {
  CheckInputFile(options.a, "image");
  CheckInputFile(options.b, "reference image");
  const ImageF a = ReadDisplayImage(options.a);
  const ImageF b = ReadDisplayImage(options.b);
  if (a.width() != b.width() || a.height() != b.height()) {
    throw Error(options.a.string() + " is " + std::to_string(a.width()) + "x" +
                std::to_string(a.height()) + " but " + options.b.string() + " is " +
                std::to_string(b.width()) + "x" + std::to_string(b.height()));
  }
  ImageU8 mask;
  MetricMask metric_mask;
  if (!options.mask.empty()) {
    CheckInputFile(options.mask, "mask");
    mask = ReadMask(options.mask);
    if (mask.width() != a.width() || mask.height() != a.height()) {
      throw Error(options.mask.string() + ": mask is " + std::to_string(mask.width()) + "x" +
                  std::to_string(mask.height()) + ", the images are " + std::to_string(a.width()) +
                  "x" + std::to_string(a.height()));
    }
    if (std::none_of(mask.values().begin(), mask.values().end(),
                     [](uint8_t m) { return m != 0; })) {
      throw Error(options.mask.string() + ": mask selects no pixel");
    }
    metric_mask.mask = &mask;
  }
  return CompareImages(a, b, metric_mask);
}

}  // namespace eyelevel
