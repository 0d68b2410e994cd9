// The omnidirectional multitask network of paper Sec. 4.1 ("Depth estimation and semantic
// segmentation"): an equirectangular branch and a cubemap branch (BiFuse, Wang et al. 2020) fused
// after every encoder stage, predicting radial depth and the DESIGN.md semantic classes. Internal
// to src/eyelevel/nn: this header includes <torch/torch.h>; other modules use depth_estimator.h.
//
//  * Equirect branch: a distortion-aware stem of rectangular filters of different vertical sizes
//    (3x9, 5x7, 7x5, 9x3, concatenated; the paper's stem after Zioulis et al. 2018), then ResNet
//    basic-block stages (stride 2 each). Convolutions wrap around the +-180 deg seam (circular
//    padding in x), zero-pad at the poles.
//  * Cubemap branch: the same encoder structure on the six faces (batched), every convolution
//    with spherical padding (each face padded with its neighbours' pixels, BiFuse).
//  * Bi-projection fusion after each stage: m_e + C(C2E(m_c)) and m_c + C(E2C(m_e)), where E2C /
//    C2E resample features between the projections (bilinear, seam- and face-border-correct) and C
//    is a 3x3 convolution.
//  * Decoders of up-projection blocks (Laina et al. 2016, with 3x3 instead of 5x5 kernels to fit
//    the CPU, and skip connections from the encoder): depth on both branches, segmentation on the
//    cubemap branch (on the equirect branch when it is the only one). The cubemap depth is
//    projected to equirect and merged with the equirect depth by a small convolution module.
//  * Depth is predicted as log-depth (metres), d = exp(clamp(y, log 0.05, log 200)).
//  * Optional occlusion-boundary head (network v2): a second output plane of the depth decoder of
//    the equirect branch (of the cubemap branch when it is the only one), the logit that a pixel
//    lies on a depth discontinuity (BoundaryTargets in depth_train.h).
#pragma once

#include <torch/torch.h>

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace eyelevel::nn {

enum class DepthBranches : int64_t { kBoth = 0, kEquirect = 1, kCubemap = 2 };

struct DepthNetConfig {
  int64_t height = 128;                             // Equirect input rows (width = 2 x height).
  int64_t stem_width = 32;                          // Stem output channels (a multiple of 4).
  std::vector<int64_t> widths = {48, 64, 96, 128};  // Encoder stage widths (stride 2 each).
  int64_t num_classes = 11;                         // DESIGN.md semantic classes.
  DepthBranches branches = DepthBranches::kBoth;
  bool boundary = false;  // The occlusion-boundary head (weight files of v1 have none).

  int64_t width() const { return 2 * height; }
  int64_t face_size() const { return height / 2; }
  // Input heights must be multiples of this (the cubemap faces halve at every stage).
  int64_t size_multiple() const { return int64_t{4} << widths.size(); }
  // Throws Error on an invalid shape.
  void Check() const;
};

std::string DepthBranchesName(DepthBranches branches);
// Parses both | equirect | cubemap; throws Error otherwise.
DepthBranches ParseDepthBranches(const std::string& name);

// Resampling between the projections (grids cached per size; thread-safe).
// Cubemap tensors are N*6 x C x F x F, faces in DESIGN.md order (r l u d f b) per item.
// E2C: equirect features N x C x h x 2h -> cubemap N*6 x C x F x F.
torch::Tensor EquirectToCube(const torch::Tensor& equi, int64_t face_size);
// C2E: cubemap features N*6 x C x F x F -> equirect N x C x height x 2 height.
torch::Tensor CubeToEquirect(const torch::Tensor& cube, int64_t height);
// Spherical padding of cubemap features: N*6 x C x F x F -> N*6 x C x (F + 2 pad_y) x (F + 2
// pad_x), each face extended with the (nearest) pixels of the faces around it.
torch::Tensor SphericalPad(const torch::Tensor& cube, int64_t pad_y, int64_t pad_x);
// Equirect padding: circular in x (across the seam), zeros in y.
torch::Tensor EquirectPad(const torch::Tensor& equi, int64_t pad_y, int64_t pad_x);

// What the network predicts for a batch, all at the input's equirect resolution.
struct DepthNetOutput {
  torch::Tensor depth;       // N x 1 x H x W metres (the fused depth, or the only branch's).
  torch::Tensor depth_equi;  // N x 1 x H x W, equirect branch (undefined without it).
  torch::Tensor depth_cube;  // N x 1 x H x W, cubemap branch projected to equirect (or undefined).
  torch::Tensor labels;      // N x num_classes x H x W logits.
  torch::Tensor boundary;    // N x 1 x H x W logits of "on a depth discontinuity" (or undefined).
};

class DepthNetImpl : public torch::nn::Module {
 public:
  explicit DepthNetImpl(const DepthNetConfig& config);
  // rgb: N x 3 x H x 2H, sRGB in [0, 1]; H = config().height.
  DepthNetOutput forward(const torch::Tensor& rgb);
  const DepthNetConfig& config() const { return config_; }

 private:
  DepthNetConfig config_;
  struct Branch;
  std::shared_ptr<Branch> equi_, cube_;
  std::vector<torch::nn::Conv2d> fuse_to_equi_, fuse_to_cube_;
  torch::nn::Sequential merge_{nullptr};
};
TORCH_MODULE(DepthNet);

// BerHu (reverse Huber, Laina et al. 2016) over the valid pixels: |e| where |e| <= c, else
// (e^2 + c^2) / 2c, with c = max|e| / 5 over the batch (not differentiated). 0 without valid
// pixels.
torch::Tensor BerHuLoss(const torch::Tensor& predicted, const torch::Tensor& truth,
                        const torch::Tensor& valid);
// Per-pixel cross-entropy of logits N x K x H x W against labels N x H x W (int64), mean.
torch::Tensor SegmentationLoss(const torch::Tensor& logits, const torch::Tensor& labels);

// Scale-invariant log loss (Eigen et al. 2014) per image, averaged over the batch:
// sqrt(mean(g^2) - lambda mean(g)^2) with g = log(predicted) - log(truth) over the valid pixels.
// lambda = 1 ignores the scale entirely; 0.85 (BTS, AdaBins) keeps a little of it. Images without
// valid pixels add 0.
torch::Tensor ScaleInvariantLogLoss(const torch::Tensor& predicted, const torch::Tensor& truth,
                                    const torch::Tensor& valid, double lambda = 0.85);

// Multi-scale gradient-matching loss (Li & Snavely 2018; Ranftl et al. 2020) on log depth: with
// R = log(predicted) - log(truth), the mean over valid neighbour pairs of |R(x+1) - R(x)| and
// |R(y+1) - R(y)|, at `scales` scales (every 2^k-th pixel), summed. Invariant to the depth's
// scale; penalises blurred or displaced depth edges. 0 without valid pairs.
torch::Tensor GradientMatchingLoss(const torch::Tensor& predicted, const torch::Tensor& truth,
                                   const torch::Tensor& valid, int scales = 4);

// Binary cross-entropy of boundary logits N x 1 x H x W against 0/1 targets, the positives
// weighted by min(negatives / positives, max_positive_weight) over the batch (boundaries are a
// few percent of the pixels).
torch::Tensor BoundaryLoss(const torch::Tensor& logits, const torch::Tensor& targets,
                           double max_positive_weight = 10.0);

// Weight files: parameters, buffers and the configuration (so LoadDepthNet rebuilds the module).
// The header lists the encoder widths, then -1 and the boundary flag (files of v1 end after the
// widths and load with boundary = false).
void SaveDepthNet(const DepthNet& net, const std::filesystem::path& path);
// Throws Error naming the file when it is missing, unreadable or not a depth network.
DepthNet LoadDepthNet(const std::filesystem::path& path);

// A network of `config` whose tensors start from `from`'s: every parameter and buffer of the same
// name and shape is copied; one that differs only in its first dimension (a head that gained
// outputs) gets the leading slice copied and keeps its initialisation for the rest. The
// networks are fully convolutional, so `config.height` may differ from `from`'s (resolution
// changes keep every weight). Returns how many tensors were copied whole.
int CopyMatchingWeights(const DepthNet& from, DepthNet& to);

}  // namespace eyelevel::nn
