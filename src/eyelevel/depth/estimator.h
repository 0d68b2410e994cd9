// Depth and semantics from the panorama alone (paper Sec. 4.1): the multitask network at its own
// resolution, edge-aware upsampling to the input size, and metric scale from the floor.
#pragma once

#include <filesystem>
#include <memory>
#include <optional>
#include <string>

#include "eyelevel/depth/boundary_snap.h"
#include "eyelevel/depth/floor_fit.h"
#include "eyelevel/image/guided_upsample.h"
#include "eyelevel/image/image.h"
#include "eyelevel/image/io.h"

namespace eyelevel {

class DepthNetwork;

struct DepthEstimateOptions {
  // Camera height above the floor in metres: when set, the depth is scaled so that the floor
  // fitted to the pixels labelled floor lies this far below the eye. Unset: the network's own
  // metric output is used as it is.
  std::optional<double> capture_height_m;
  GuidedUpsampleOptions upsample;
  // With a network that has the occlusion-boundary head (v2): turn its blurred depth edges into
  // steps on the image's edges at the network's resolution, before upsampling (boundary_snap.h).
  bool snap_boundaries = true;
  BoundarySnapOptions snap;
  // Network depth is noisier than a depth sensor's: the floor fit accepts points within 5% of
  // the camera height of the plane (2% for sensor depth) and needs 30% of them on it (50%).
  FloorFitOptions floor = [] {
    FloorFitOptions o;
    o.inlier_fraction = 0.05;
    o.min_inlier_ratio = 0.3;
    return o;
  }();
};

struct DepthEstimate {
  DepthMap depth;   // Radial metres at the input's size (+inf where the network saw sky).
  LabelMap labels;  // DESIGN.md classes at the input's size.
  // Occlusion-boundary probabilities at the input's size (bilinear), for the LDI's edge test;
  // empty when the network has no boundary head.
  ImageF boundary;
  BoundarySnapStats snap;         // What the boundary snapping did (zeros without it).
  std::optional<FloorFit> floor;  // Fitted to the network-resolution depth (before scaling).
  std::string floor_failure;      // Why the floor fit failed, when `floor` is empty.
  double scale = 1.0;             // Applied to the network's depth (1 without a capture height).
  std::string scale_source;       // "floor fit" or "network (unscaled)", for the log.
  double network_ms = 0.0;        // Time of the network forward.
};

// Loads the network: `weights` if given, else depth_net.pt in FindModelsDir's folders
// (`models_dir` when given). Throws Error naming the file when it cannot be loaded.
std::shared_ptr<const DepthNetwork> LoadDepthNetwork(const std::filesystem::path& weights = {},
                                                     const std::filesystem::path& models_dir = {});

// The network's view of a panorama: sRGB in [0, 1]. Linear (HDR/EXR) input is first exposed so
// its median luminance is 0.18 (mid-grey), since clamping raw HDR values would show the network
// an overexposed image.
ImageF NetworkInput(const ColorImage& image);

// Estimates depth and labels of the sRGB panorama `srgb` (2:1, any size). Pixels labelled sky get
// +inf depth. With options.capture_height_m and a floor fit that fails, throws Error saying why
// (a user who gave the height expects it to be used).
DepthEstimate EstimateDepth(const ImageF& srgb, const DepthNetwork& network,
                            const DepthEstimateOptions& options = {});

}  // namespace eyelevel
