// Inference with the multitask depth network (nn/depth_net.h) without LibTorch types:
// src/eyelevel/depth/estimator.cc calls this.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>

namespace eyelevel {

// File name of the shipped weights in models/.
inline constexpr const char* kDepthNetWeights = "depth_net.pt";

// A loaded depth network, ready for inference on the CPU. Not thread-safe (one Run at a time).
class DepthNetwork {
 public:
  // Loads a file written by `eyelevel train depth`; sets LibTorch's thread count to
  // NumThreads(). Throws Error naming the file when it is missing, unreadable or not a depth
  // network.
  static std::unique_ptr<DepthNetwork> Load(const std::filesystem::path& path);
  ~DepthNetwork();
  DepthNetwork(const DepthNetwork&) = delete;
  DepthNetwork& operator=(const DepthNetwork&) = delete;

  // The network's input rows (its width is twice that).
  int input_height() const;
  int input_width() const { return 2 * input_height(); }
  int num_classes() const;
  std::string branches() const;  // both | equirect | cubemap
  int64_t num_parameters() const;
  // Whether the network has the occlusion-boundary head (network v2).
  bool has_boundary() const;

  // rgb: input_height() x input_width() x 3 interleaved sRGB in [0, 1]. Writes the radial depth
  // in metres (input_height() x input_width(), > 0 and finite) and the most likely class per pixel,
  // and, when `boundary` is given and has_boundary(), the probability that each pixel lies on a
  // depth discontinuity.
  void Run(const float* rgb, float* depth_m, uint8_t* labels, float* boundary = nullptr) const;

 private:
  struct Impl;
  explicit DepthNetwork(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace eyelevel
