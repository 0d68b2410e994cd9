#include "eyelevel/depth/estimator.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <vector>

#include "eyelevel/image/resample.h"
#include "eyelevel/nn/depth_inference.h"
#include "eyelevel/nn/model_files.h"
#include "eyelevel/util/error.h"
#include "eyelevel/util/timer.h"

namespace eyelevel {
namespace {

constexpr uint8_t kSkyLabel = 4;  // DESIGN.md.

}  // namespace

ImageF NetworkInput(const ColorImage& image) {
  if (image.encoding == ColorEncoding::kSrgb) return image.rgb;
  std::vector<float> luminance;
  luminance.reserve(image.rgb.num_pixels());
  for (size_t i = 0; i < image.rgb.num_pixels(); ++i) {
    const float* p = image.rgb.data() + 3 * i;
    const float y = 0.2126f * p[0] + 0.7152f * p[1] + 0.0722f * p[2];
    if (std::isfinite(y) && y > 0.0f) luminance.push_back(y);
  }
  ColorImage exposed = image;
  if (!luminance.empty()) {
    const auto mid = luminance.begin() + static_cast<std::ptrdiff_t>(luminance.size() / 2);
    std::nth_element(luminance.begin(), mid, luminance.end());
    const float gain = 0.18f / *mid;
    for (float& v : exposed.rgb.values()) v = std::isfinite(v) ? v * gain : 0.0f;
  }
  return ConvertEncoding(exposed, ColorEncoding::kSrgb).rgb;
}

std::shared_ptr<const DepthNetwork> LoadDepthNetwork(const std::filesystem::path& weights,
                                                     const std::filesystem::path& models_dir) {
  const std::filesystem::path path =
      !weights.empty()
          ? weights
          : FindModelsDir({kDepthNetWeights}, models_dir, "depth network") / kDepthNetWeights;
  std::shared_ptr<const DepthNetwork> net = DepthNetwork::Load(path);
  spdlog::debug("depth network: {} ({} branches, {} parameters, input {}x{})", path.string(),
                net->branches(), net->num_parameters(), net->input_width(), net->input_height());
  return net;
}

DepthEstimate EstimateDepth(const ImageF& srgb, const DepthNetwork& network,
                            const DepthEstimateOptions& options) {
  if (srgb.channels() != 3) throw Error("depth estimation needs an RGB panorama");
  if (srgb.width() != 2 * srgb.height()) {
    throw Error("depth estimation needs a 2:1 equirect panorama, got " +
                std::to_string(srgb.width()) + "x" + std::to_string(srgb.height()));
  }
  if (options.capture_height_m &&
      !(std::isfinite(*options.capture_height_m) && *options.capture_height_m > 0.0)) {
    throw Error("capture height must be a positive number of metres");
  }
  const int h = network.input_height(), w = network.input_width();
  std::optional<ScopedTimer> timer(std::in_place, "estimate: network");
  const ImageF small = srgb.width() == w ? srgb : ResizeEquirect(srgb, w, h);
  DepthMap depth_low(w, h, 1);
  LabelMap labels_low(w, h, 1);
  ImageF boundary_low;
  if (network.has_boundary()) boundary_low = ImageF(w, h, 1);
  const auto t0 = std::chrono::steady_clock::now();
  network.Run(small.data(), depth_low.data(), labels_low.data(),
              boundary_low.empty() ? nullptr : boundary_low.data());
  DepthEstimate out;
  out.network_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  // The classes decide sky: it is at infinity whatever depth the network's regression says.
  for (size_t i = 0; i < depth_low.num_pixels(); ++i) {
    if (labels_low.data()[i] == kSkyLabel)
      depth_low.data()[i] = std::numeric_limits<float>::infinity();
  }

  if (!boundary_low.empty() && options.snap_boundaries) {
    timer.emplace("estimate: boundary snap");
    depth_low = SnapDepthToBoundaries(depth_low, boundary_low, small, options.snap, &out.snap);
    spdlog::debug("estimate: {} boundary pixels, {} snapped to one side ({} by the colour edge)",
                  out.snap.band_pixels, out.snap.snapped_pixels, out.snap.color_decided);
  }

  timer.emplace("estimate: metric scale");
  out.floor = FitFloor(depth_low, labels_low, options.floor, &out.floor_failure);
  if (options.capture_height_m) {
    if (!out.floor) {
      throw Error("cannot scale the estimated depth to the capture height: floor fit failed (" +
                  out.floor_failure +
                  "); run without --capture-height-m to use the network's own scale");
    }
    out.scale = out.floor->Scale(*options.capture_height_m);
    out.scale_source = "floor fit";
    depth_low = ScaleDepth(depth_low, out.scale);
  } else {
    out.scale_source = "network (unscaled)";
  }

  timer.emplace("estimate: upsample");
  if (!boundary_low.empty()) {
    out.boundary = srgb.width() == w ? boundary_low
                                     : ResizeEquirect(boundary_low, srgb.width(), srgb.height());
  }
  if (srgb.width() == w) {
    out.depth = std::move(depth_low);
    out.labels = std::move(labels_low);
  } else if (srgb.width() < w) {
    // A panorama smaller than the network's input: plain downsampling (no edge to follow).
    out.depth = ResizeDepth(depth_low, srgb.width(), srgb.height());
    out.labels = ResizeNearest(labels_low, srgb.width(), srgb.height());
  } else {
    out.depth = UpsampleDepthGuided(depth_low, srgb, options.upsample);
    out.labels = UpsampleLabelsGuided(labels_low, srgb, options.upsample);
  }
  return out;
}

}  // namespace eyelevel
