#include "eyelevel/nn/depth_net.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <map>
#include <mutex>
#include <tuple>
#include <utility>

#include "eyelevel/geometry/cubemap.h"
#include "eyelevel/geometry/sphere.h"
#include "eyelevel/nn/modules.h"
#include "eyelevel/util/error.h"

namespace eyelevel::nn {
namespace {

namespace F = torch::nn::functional;

constexpr double kMinDepthM = 0.05;
constexpr double kMaxDepthM = 200.0;
// The boundary head starts by saying "no boundary" with probability 0.95 (boundaries are a few
// percent of the pixels).
const double kBoundaryPriorLogit = std::log(0.05 / 0.95);

// ---- Projection grids, cached per size -------------------------------------------------------

// E2C grid for grid_sample over the equirect map padded by one column on each side (so bilinear
// sampling wraps across the seam): 6 x F x F x 2, normalised coordinates (align_corners false).
torch::Tensor MakeE2CGrid(int64_t face_size, int64_t height) {
  const int64_t width = 2 * height;
  std::vector<float> grid(static_cast<size_t>(6 * face_size * face_size * 2));
  size_t i = 0;
  for (const CubeFace face : kCubeFaces) {
    for (int64_t v = 0; v < face_size; ++v) {
      for (int64_t u = 0; u < face_size; ++u) {
        const Eigen::Vector3d d = CubeFacePixelToDirection(
            face, static_cast<double>(u), static_cast<double>(v), static_cast<int>(face_size));
        const PixelCoord p =
            DirectionToEquirectPixel(d, static_cast<int>(width), static_cast<int>(height));
        grid[i++] = static_cast<float>((p.x + 1.0 + 0.5) / (width + 2) * 2.0 - 1.0);
        grid[i++] = static_cast<float>((p.y + 0.5) / height * 2.0 - 1.0);
      }
    }
  }
  return torch::from_blob(grid.data(), {6, face_size, face_size, 2}).clone();
}

// C2E grid over the six spherically padded (by 1) faces stacked vertically: 1 x H x W x 2.
torch::Tensor MakeC2EGrid(int64_t height, int64_t face_size) {
  const int64_t width = 2 * height;
  const int64_t padded = face_size + 2;
  std::vector<float> grid(static_cast<size_t>(height * width * 2));
  size_t i = 0;
  for (int64_t y = 0; y < height; ++y) {
    for (int64_t x = 0; x < width; ++x) {
      const Eigen::Vector3d d =
          EquirectPixelToDirection(static_cast<double>(x), static_cast<double>(y),
                                   static_cast<int>(width), static_cast<int>(height));
      const CubeFaceCoord c = DirectionToCubeFacePixel(d, static_cast<int>(face_size));
      const double row = static_cast<double>(static_cast<int>(c.face) * padded) + c.v + 1.0;
      grid[i++] = static_cast<float>((c.u + 1.0 + 0.5) / padded * 2.0 - 1.0);
      grid[i++] = static_cast<float>((row + 0.5) / (6 * padded) * 2.0 - 1.0);
    }
  }
  return torch::from_blob(grid.data(), {1, height, width, 2}).clone();
}

// Spherical padding as a gather: for every pixel of the padded faces, the flat index (face, v,
// u) of the nearest pixel in the direction it looks at.
torch::Tensor MakePadIndex(int64_t face_size, int64_t pad_y, int64_t pad_x) {
  const int64_t ph = face_size + 2 * pad_y, pw = face_size + 2 * pad_x;
  std::vector<int64_t> index(static_cast<size_t>(6 * ph * pw));
  size_t i = 0;
  const int f = static_cast<int>(face_size);
  for (const CubeFace face : kCubeFaces) {
    for (int64_t v = -pad_y; v < face_size + pad_y; ++v) {
      for (int64_t u = -pad_x; u < face_size + pad_x; ++u) {
        int64_t src = 0;
        if (u >= 0 && u < face_size && v >= 0 && v < face_size) {
          src = (static_cast<int64_t>(face) * face_size + v) * face_size + u;
        } else {
          const Eigen::Vector3d d =
              CubeFacePixelToDirection(face, static_cast<double>(u), static_cast<double>(v), f);
          const CubeFaceCoord c = DirectionToCubeFacePixel(d, f);
          const int64_t su = std::clamp<int64_t>(std::llround(c.u), 0, face_size - 1);
          const int64_t sv = std::clamp<int64_t>(std::llround(c.v), 0, face_size - 1);
          src = (static_cast<int64_t>(c.face) * face_size + sv) * face_size + su;
        }
        index[i++] = src;
      }
    }
  }
  return torch::from_blob(index.data(), {static_cast<int64_t>(index.size())}, torch::kInt64)
      .clone();
}

template <typename Key>
const torch::Tensor& Cached(std::map<Key, torch::Tensor>& cache, const Key& key,
                            const std::function<torch::Tensor()>& make) {
  static std::mutex mutex;
  const std::lock_guard lock(mutex);
  auto it = cache.find(key);
  if (it == cache.end()) it = cache.emplace(key, make()).first;
  return it->second;
}

// ---- Building blocks -------------------------------------------------------------------------

// Where a convolution runs: on equirect maps (seam-wrapping padding) or cubemap faces
// (spherical padding).
enum class Domain { kEquirect, kCube };

torch::Tensor Pad(Domain domain, const torch::Tensor& x, int64_t pad_y, int64_t pad_x) {
  if (pad_y == 0 && pad_x == 0) return x;
  return domain == Domain::kEquirect ? EquirectPad(x, pad_y, pad_x) : SphericalPad(x, pad_y, pad_x);
}

// A convolution whose padding follows the sphere (kernel kh x kw, odd).
class SphereConvImpl : public torch::nn::Module {
 public:
  SphereConvImpl(Domain domain, int64_t in, int64_t out, int64_t kh, int64_t kw, int64_t stride,
                 bool bias = false)
      : domain_(domain), kh_(kh), kw_(kw) {
    conv_ = register_module(
        "conv",
        torch::nn::Conv2d(torch::nn::Conv2dOptions(in, out, {kh, kw}).stride(stride).bias(bias)));
  }
  torch::Tensor forward(const torch::Tensor& x) {
    return conv_->forward(Pad(domain_, x, kh_ / 2, kw_ / 2));
  }

 private:
  Domain domain_;
  int64_t kh_, kw_;
  torch::nn::Conv2d conv_{nullptr};
};
TORCH_MODULE(SphereConv);

// The distortion-aware stem: rectangular filters 3x9, 5x7, 7x5, 9x3, stride 2, concatenated.
class StemImpl : public torch::nn::Module {
 public:
  StemImpl(Domain domain, int64_t out) {
    const int64_t shapes[4][2] = {{3, 9}, {5, 7}, {7, 5}, {9, 3}};
    for (int k = 0; k < 4; ++k) {
      convs_.push_back(
          register_module("conv" + std::to_string(k),
                          SphereConv(domain, 3, out / 4, shapes[k][0], shapes[k][1], 2)));
    }
    bn_ = register_module("bn", torch::nn::BatchNorm2d(out));
  }
  torch::Tensor forward(const torch::Tensor& x) {
    std::vector<torch::Tensor> parts;
    for (SphereConv& c : convs_) parts.push_back(c->forward(x));
    return torch::relu(bn_->forward(torch::cat(parts, 1)));
  }

 private:
  std::vector<SphereConv> convs_;
  torch::nn::BatchNorm2d bn_{nullptr};
};
TORCH_MODULE(Stem);

// ResNet basic block, stride 2, with a 1x1 projection shortcut.
class BasicBlockImpl : public torch::nn::Module {
 public:
  BasicBlockImpl(Domain domain, int64_t in, int64_t out) {
    conv1_ = register_module("conv1", SphereConv(domain, in, out, 3, 3, 2));
    bn1_ = register_module("bn1", torch::nn::BatchNorm2d(out));
    conv2_ = register_module("conv2", SphereConv(domain, out, out, 3, 3, 1));
    bn2_ = register_module("bn2", torch::nn::BatchNorm2d(out));
    shortcut_ = register_module(
        "shortcut", torch::nn::Conv2d(torch::nn::Conv2dOptions(in, out, 1).stride(2).bias(false)));
    bn_shortcut_ = register_module("bn_shortcut", torch::nn::BatchNorm2d(out));
  }
  torch::Tensor forward(const torch::Tensor& x) {
    torch::Tensor y = torch::relu(bn1_->forward(conv1_->forward(x)));
    y = bn2_->forward(conv2_->forward(y));
    return torch::relu(y + bn_shortcut_->forward(shortcut_->forward(x)));
  }

 private:
  SphereConv conv1_{nullptr}, conv2_{nullptr};
  torch::nn::BatchNorm2d bn1_{nullptr}, bn2_{nullptr}, bn_shortcut_{nullptr};
  torch::nn::Conv2d shortcut_{nullptr};
};
TORCH_MODULE(BasicBlock);

// Up-projection (Laina et al. 2016): 2x upsampling, then conv-BN-ReLU-conv-BN plus a projection
// conv-BN, summed, ReLU; here with 3x3 kernels and the encoder's skip features added first.
class UpProjectionImpl : public torch::nn::Module {
 public:
  UpProjectionImpl(Domain domain, int64_t in, int64_t skip, int64_t out) {
    conv1_ = register_module("conv1", SphereConv(domain, in + skip, out, 3, 3, 1));
    bn1_ = register_module("bn1", torch::nn::BatchNorm2d(out));
    conv2_ = register_module("conv2", SphereConv(domain, out, out, 3, 3, 1));
    bn2_ = register_module("bn2", torch::nn::BatchNorm2d(out));
    proj_ = register_module("proj", SphereConv(domain, in + skip, out, 3, 3, 1));
    bn_proj_ = register_module("bn_proj", torch::nn::BatchNorm2d(out));
  }
  torch::Tensor forward(const torch::Tensor& x, const torch::Tensor& skip) {
    torch::Tensor up = F::interpolate(x, F::InterpolateFuncOptions()
                                             .scale_factor(std::vector<double>{2.0, 2.0})
                                             .mode(torch::kNearest));
    if (skip.defined()) up = torch::cat({up, skip}, 1);
    torch::Tensor y = torch::relu(bn1_->forward(conv1_->forward(up)));
    y = bn2_->forward(conv2_->forward(y));
    return torch::relu(y + bn_proj_->forward(proj_->forward(up)));
  }

 private:
  SphereConv conv1_{nullptr}, conv2_{nullptr}, proj_{nullptr};
  torch::nn::BatchNorm2d bn1_{nullptr}, bn2_{nullptr}, bn_proj_{nullptr};
};
TORCH_MODULE(UpProjection);

// A decoder of up-projections from the deepest stage back to the stem's resolution, then a 3x3
// head to `out` planes and a final 2x bilinear upsampling to the input resolution.
class DecoderImpl : public torch::nn::Module {
 public:
  DecoderImpl(Domain domain, const DepthNetConfig& c, int64_t out, double head_bias) {
    const std::vector<int64_t>& w = c.widths;
    const int64_t n = static_cast<int64_t>(w.size());
    for (int64_t k = n - 1; k >= 0; --k) {
      // Up from stage k to the resolution of stage k-1 (or the stem), with that stage's skip.
      const int64_t in = w[static_cast<size_t>(k)];
      const int64_t skip = k > 0 ? w[static_cast<size_t>(k - 1)] : c.stem_width;
      const int64_t out_ch = k > 0 ? w[static_cast<size_t>(k - 1)] : c.stem_width;
      ups_.push_back(
          register_module("up" + std::to_string(k), UpProjection(domain, in, skip, out_ch)));
    }
    head_ = register_module("head", SphereConv(domain, c.stem_width, out, 3, 3, 1, true));
    torch::NoGradGuard no_grad;
    for (auto& p : head_->named_parameters()) {
      if (p.key().find("bias") != std::string::npos) p.value().fill_(head_bias);
    }
  }
  // Sets the bias of output plane `plane` of the head.
  void SetHeadBias(int64_t plane, double bias) {
    torch::NoGradGuard no_grad;
    for (auto& p : head_->named_parameters()) {
      if (p.key().find("bias") != std::string::npos) p.value()[plane].fill_(bias);
    }
  }
  // features: the stem output then every stage's output (fused).
  torch::Tensor forward(const std::vector<torch::Tensor>& features) {
    torch::Tensor x = features.back();
    const size_t n = features.size() - 1;  // Stages.
    for (size_t i = 0; i < ups_.size(); ++i) x = ups_[i]->forward(x, features[n - 1 - i]);
    x = head_->forward(x);
    return F::interpolate(x, F::InterpolateFuncOptions()
                                 .scale_factor(std::vector<double>{2.0, 2.0})
                                 .mode(torch::kBilinear)
                                 .align_corners(false));
  }

 private:
  std::vector<UpProjection> ups_;
  SphereConv head_{nullptr};
};
TORCH_MODULE(Decoder);

torch::Tensor ToDepth(const torch::Tensor& log_depth) {
  return torch::exp(torch::clamp(log_depth, std::log(kMinDepthM), std::log(kMaxDepthM)));
}

}  // namespace

// ---- Public helpers ------------------------------------------------------------------------

void DepthNetConfig::Check() const {
  if (widths.empty()) throw Error("depth network: at least one encoder stage is needed");
  if (height <= 0 || height % size_multiple() != 0) {
    throw Error("depth network: input height " + std::to_string(height) +
                " must be a positive multiple of " + std::to_string(size_multiple()));
  }
  if (stem_width <= 0 || stem_width % 4 != 0) {
    throw Error("depth network: stem width must be a positive multiple of 4");
  }
  for (const int64_t w : widths) {
    if (w <= 0) throw Error("depth network: stage widths must be positive");
  }
  if (num_classes < 2) throw Error("depth network: at least 2 classes are needed");
}

std::string DepthBranchesName(DepthBranches branches) {
  switch (branches) {
    case DepthBranches::kBoth:
      return "both";
    case DepthBranches::kEquirect:
      return "equirect";
    case DepthBranches::kCubemap:
      return "cubemap";
  }
  EL_UNREACHABLE();
}

DepthBranches ParseDepthBranches(const std::string& name) {
  if (name == "both") return DepthBranches::kBoth;
  if (name == "equirect") return DepthBranches::kEquirect;
  if (name == "cubemap") return DepthBranches::kCubemap;
  throw Error("unknown network branches '" + name + "' (expected both, equirect or cubemap)");
}

torch::Tensor EquirectPad(const torch::Tensor& equi, int64_t pad_y, int64_t pad_x) {
  torch::Tensor x = equi;
  if (pad_x > 0) {
    const int64_t w = x.size(3);
    EL_CHECK_LE(pad_x, w);
    x = torch::cat({x.narrow(3, w - pad_x, pad_x), x, x.narrow(3, 0, pad_x)}, 3);
  }
  if (pad_y > 0) x = F::pad(x, F::PadFuncOptions({0, 0, pad_y, pad_y}));
  return x;
}

torch::Tensor SphericalPad(const torch::Tensor& cube, int64_t pad_y, int64_t pad_x) {
  EL_CHECK_EQ(cube.dim(), 4);
  EL_CHECK_EQ(cube.size(0) % 6, 0);
  EL_CHECK_EQ(cube.size(2), cube.size(3));
  const int64_t n = cube.size(0) / 6, c = cube.size(1), f = cube.size(2);
  static std::map<std::tuple<int64_t, int64_t, int64_t>, torch::Tensor> cache;
  const torch::Tensor& index = Cached<std::tuple<int64_t, int64_t, int64_t>>(
      cache, {f, pad_y, pad_x}, [&] { return MakePadIndex(f, pad_y, pad_x); });
  // N*6 x C x F x F -> N x C x (6 F F), gather, back.
  const torch::Tensor flat =
      cube.reshape({n, 6, c, f * f}).transpose(1, 2).reshape({n, c, 6 * f * f});
  const torch::Tensor padded = flat.index_select(2, index.to(cube.device()));
  const int64_t ph = f + 2 * pad_y, pw = f + 2 * pad_x;
  return padded.view({n, c, 6, ph * pw}).transpose(1, 2).reshape({n * 6, c, ph, pw});
}

torch::Tensor EquirectToCube(const torch::Tensor& equi, int64_t face_size) {
  EL_CHECK_EQ(equi.dim(), 4);
  EL_CHECK_EQ(equi.size(3), 2 * equi.size(2));
  const int64_t n = equi.size(0), c = equi.size(1), h = equi.size(2);
  static std::map<std::pair<int64_t, int64_t>, torch::Tensor> cache;
  const torch::Tensor& grid = Cached<std::pair<int64_t, int64_t>>(
      cache, {face_size, h}, [&] { return MakeE2CGrid(face_size, h); });
  const torch::Tensor padded = EquirectPad(equi, 0, 1);  // N x C x h x (2h + 2).
  // Every item's map is sampled by the six face grids: repeat the map per face.
  const torch::Tensor src =
      padded.unsqueeze(1).expand({n, 6, c, h, 2 * h + 2}).reshape({n * 6, c, h, 2 * h + 2});
  const torch::Tensor g = grid.to(equi.device()).repeat({n, 1, 1, 1});
  return F::grid_sample(src, g,
                        F::GridSampleFuncOptions()
                            .mode(torch::kBilinear)
                            .padding_mode(torch::kBorder)
                            .align_corners(false));
}

torch::Tensor CubeToEquirect(const torch::Tensor& cube, int64_t height) {
  EL_CHECK_EQ(cube.dim(), 4);
  EL_CHECK_EQ(cube.size(0) % 6, 0);
  const int64_t n = cube.size(0) / 6, c = cube.size(1), f = cube.size(2);
  static std::map<std::pair<int64_t, int64_t>, torch::Tensor> cache;
  const torch::Tensor& grid = Cached<std::pair<int64_t, int64_t>>(
      cache, {height, f}, [&] { return MakeC2EGrid(height, f); });
  // Pad every face by one pixel from its neighbours, then stack the six faces vertically.
  const torch::Tensor padded = SphericalPad(cube, 1, 1);  // N*6 x C x (f+2) x (f+2).
  const torch::Tensor stacked =
      padded.view({n, 6, c, f + 2, f + 2}).transpose(1, 2).reshape({n, c, 6 * (f + 2), f + 2});
  const torch::Tensor g = grid.to(cube.device()).expand({n, height, 2 * height, 2});
  return F::grid_sample(stacked, g,
                        F::GridSampleFuncOptions()
                            .mode(torch::kBilinear)
                            .padding_mode(torch::kBorder)
                            .align_corners(false));
}

// ---- The network -----------------------------------------------------------------------------

struct DepthNetImpl::Branch {
  Stem stem{nullptr};
  std::vector<BasicBlock> stages;
  Decoder depth{nullptr};
  Decoder labels{nullptr};  // Only on the branch that segments.
};

DepthNetImpl::DepthNetImpl(const DepthNetConfig& config) : config_(config) {
  config_.Check();
  const bool use_equi = config_.branches != DepthBranches::kCubemap;
  const bool use_cube = config_.branches != DepthBranches::kEquirect;
  const double head_bias = std::log(3.0);  // Start at 3 m everywhere.
  // The boundary head rides on the equirect depth decoder (full resolution, the branch that
  // sees the image undistorted along rows), or on the cubemap one when it is alone.
  auto make_branch = [&](Domain domain, const std::string& name, bool segments, bool boundary) {
    auto b = std::make_shared<Branch>();
    b->stem = register_module(name + "_stem", Stem(domain, config_.stem_width));
    int64_t in = config_.stem_width;
    for (size_t k = 0; k < config_.widths.size(); ++k) {
      b->stages.push_back(register_module(name + "_stage" + std::to_string(k),
                                          BasicBlock(domain, in, config_.widths[k])));
      in = config_.widths[k];
    }
    b->depth =
        register_module(name + "_depth", Decoder(domain, config_, boundary ? 2 : 1, head_bias));
    if (boundary) b->depth->SetHeadBias(1, kBoundaryPriorLogit);
    if (segments) {
      b->labels =
          register_module(name + "_labels", Decoder(domain, config_, config_.num_classes, 0.0));
    }
    return b;
  };
  if (use_equi) equi_ = make_branch(Domain::kEquirect, "equi", !use_cube, config_.boundary);
  if (use_cube) cube_ = make_branch(Domain::kCube, "cube", true, config_.boundary && !use_equi);
  if (use_equi && use_cube) {
    for (size_t k = 0; k < config_.widths.size(); ++k) {
      const int64_t w = config_.widths[k];
      auto conv = [&] {
        return torch::nn::Conv2d(torch::nn::Conv2dOptions(w, w, 3).padding(1).bias(false));
      };
      fuse_to_equi_.push_back(register_module("fuse_to_equi" + std::to_string(k), conv()));
      fuse_to_cube_.push_back(register_module("fuse_to_cube" + std::to_string(k), conv()));
      // Start with small cross-branch contributions.
      torch::NoGradGuard no_grad;
      fuse_to_equi_.back()->weight.mul_(0.1);
      fuse_to_cube_.back()->weight.mul_(0.1);
    }
    merge_ = register_module(
        "merge",
        torch::nn::Sequential(
            torch::nn::Conv2d(torch::nn::Conv2dOptions(2 + 3, 16, 3).padding(1)), torch::nn::ReLU(),
            torch::nn::Conv2d(torch::nn::Conv2dOptions(16, 16, 3).padding(1)), torch::nn::ReLU(),
            torch::nn::Conv2d(torch::nn::Conv2dOptions(16, 1, 3).padding(1))));
  }
}

DepthNetOutput DepthNetImpl::forward(const torch::Tensor& rgb) {
  EL_CHECK_EQ(rgb.dim(), 4);
  EL_CHECK_EQ(rgb.size(1), 3);
  EL_CHECK_EQ(rgb.size(2), config_.height);
  EL_CHECK_EQ(rgb.size(3), config_.width());
  const int64_t h = config_.height;
  // Normalise around mid-grey.
  const torch::Tensor x = (rgb - 0.5) * 4.0;
  std::vector<torch::Tensor> fe, fc;  // Stem + stage features per branch.
  if (equi_) fe.push_back(equi_->stem->forward(x));
  if (cube_) fc.push_back(cube_->stem->forward(EquirectToCube(x, config_.face_size())));
  for (size_t k = 0; k < config_.widths.size(); ++k) {
    torch::Tensor e, c;
    if (equi_) e = equi_->stages[k]->forward(fe.back());
    if (cube_) c = cube_->stages[k]->forward(fc.back());
    if (equi_ && cube_) {
      // Bi-projection fusion, both from the pre-fusion features.
      const torch::Tensor e2c = EquirectToCube(e, c.size(2));
      const torch::Tensor c2e = CubeToEquirect(c, e.size(2));
      e = e + fuse_to_equi_[k]->forward(c2e);
      c = c + fuse_to_cube_[k]->forward(e2c);
    }
    if (equi_) fe.push_back(e);
    if (cube_) fc.push_back(c);
  }
  DepthNetOutput out;
  torch::Tensor log_equi, log_cube;
  // Splits a depth decoder's planes: log depth, then the boundary logit when there is one.
  auto split = [&](const torch::Tensor& planes, torch::Tensor& log_depth) {
    log_depth = planes.narrow(1, 0, 1);
    if (planes.size(1) > 1) out.boundary = planes.narrow(1, 1, 1);
  };
  if (equi_) {
    split(equi_->depth->forward(fe), log_equi);
    out.depth_equi = ToDepth(log_equi);
  }
  if (cube_) {
    split(CubeToEquirect(cube_->depth->forward(fc), h), log_cube);
    out.depth_cube = ToDepth(log_cube);
    out.labels = CubeToEquirect(cube_->labels->forward(fc), h);
  } else {
    out.labels = equi_->labels->forward(fe);
  }
  if (equi_ && cube_) {
    // Merge: the mean log-depth plus a learned correction from both depths and the image.
    const torch::Tensor both = torch::cat({log_equi, log_cube, x}, 1);
    out.depth = ToDepth(0.5 * (log_equi + log_cube) + merge_->forward(both));
  } else {
    out.depth = equi_ ? out.depth_equi : out.depth_cube;
  }
  return out;
}

torch::Tensor BerHuLoss(const torch::Tensor& predicted, const torch::Tensor& truth,
                        const torch::Tensor& valid) {
  const torch::Tensor mask = valid.to(torch::kBool);
  const torch::Tensor safe_truth = torch::where(mask, truth, predicted.detach());
  const torch::Tensor e = torch::abs(predicted - safe_truth).masked_select(mask);
  if (e.numel() == 0) return predicted.sum() * 0.0;
  const torch::Tensor c = torch::clamp_min(0.2 * e.max().detach(), 1e-6);
  const torch::Tensor l2 = (e * e + c * c) / (2.0 * c);
  return torch::where(e <= c, e, l2).mean();
}

torch::Tensor SegmentationLoss(const torch::Tensor& logits, const torch::Tensor& labels) {
  return F::cross_entropy(logits, labels);
}

namespace {

// log(predicted) - log(truth) where valid, 0 elsewhere (no gradient through invalid pixels).
torch::Tensor LogResidual(const torch::Tensor& predicted, const torch::Tensor& truth,
                          const torch::Tensor& valid) {
  const torch::Tensor mask = valid.to(torch::kBool);
  const torch::Tensor safe_p = torch::where(mask, predicted, torch::ones_like(predicted));
  const torch::Tensor safe_t = torch::where(mask, truth, torch::ones_like(truth));
  return torch::where(mask, torch::log(torch::clamp_min(safe_p, 1e-6)) - torch::log(safe_t),
                      torch::zeros_like(predicted));
}

}  // namespace

torch::Tensor ScaleInvariantLogLoss(const torch::Tensor& predicted, const torch::Tensor& truth,
                                    const torch::Tensor& valid, double lambda) {
  EL_CHECK_EQ(predicted.dim(), 4);
  const torch::Tensor g = LogResidual(predicted, truth, valid).flatten(1);
  const torch::Tensor n = valid.flatten(1).sum(1);
  const torch::Tensor has = n > 0;
  const torch::Tensor safe_n = torch::clamp_min(n, 1.0);
  const torch::Tensor mean = g.sum(1) / safe_n;
  const torch::Tensor mean_sq = (g * g).sum(1) / safe_n;
  // The variance term is >= 0 for lambda <= 1; the epsilon keeps sqrt differentiable at 0.
  const torch::Tensor per_image =
      torch::sqrt(torch::clamp_min(mean_sq - lambda * mean * mean, 0.0) + 1e-8);
  return torch::where(has, per_image, torch::zeros_like(per_image)).mean();
}

torch::Tensor GradientMatchingLoss(const torch::Tensor& predicted, const torch::Tensor& truth,
                                   const torch::Tensor& valid, int scales) {
  EL_CHECK_EQ(predicted.dim(), 4);
  EL_CHECK_GE(scales, 1);
  const torch::Tensor r_full = LogResidual(predicted, truth, valid);
  const torch::Tensor v_full = valid.to(predicted.dtype());
  torch::Tensor total = predicted.sum() * 0.0;
  for (int k = 0; k < scales; ++k) {
    const int64_t step = int64_t{1} << k;
    if (r_full.size(2) < 2 * step || r_full.size(3) < 2 * step) break;
    const torch::Tensor r =
        r_full.slice(2, 0, r_full.size(2), step).slice(3, 0, r_full.size(3), step);
    const torch::Tensor v =
        v_full.slice(2, 0, v_full.size(2), step).slice(3, 0, v_full.size(3), step);
    const int64_t h = r.size(2), w = r.size(3);
    const torch::Tensor vx = v.narrow(3, 1, w - 1) * v.narrow(3, 0, w - 1);
    const torch::Tensor vy = v.narrow(2, 1, h - 1) * v.narrow(2, 0, h - 1);
    const torch::Tensor gx = (r.narrow(3, 1, w - 1) - r.narrow(3, 0, w - 1)).abs() * vx;
    const torch::Tensor gy = (r.narrow(2, 1, h - 1) - r.narrow(2, 0, h - 1)).abs() * vy;
    const torch::Tensor pairs = vx.sum() + vy.sum();
    total = total + (gx.sum() + gy.sum()) / torch::clamp_min(pairs, 1.0);
  }
  return total;
}

torch::Tensor BoundaryLoss(const torch::Tensor& logits, const torch::Tensor& targets,
                           double max_positive_weight) {
  const torch::Tensor positives = targets.sum().detach();
  const torch::Tensor negatives = static_cast<double>(targets.numel()) - positives;
  const torch::Tensor weight =
      torch::clamp(negatives / torch::clamp_min(positives, 1.0), 1.0, max_positive_weight);
  return F::binary_cross_entropy_with_logits(
      logits, targets,
      F::BinaryCrossEntropyWithLogitsFuncOptions().pos_weight(weight.reshape({1})));
}

void SaveDepthNet(const DepthNet& net, const std::filesystem::path& path) {
  const DepthNetConfig& c = net->config();
  std::vector<int64_t> meta = {kWeightFormat, static_cast<int64_t>(NetKind::kMultitaskDepth),
                               c.height,      c.stem_width,
                               c.num_classes, static_cast<int64_t>(c.branches)};
  meta.insert(meta.end(), c.widths.begin(), c.widths.end());
  meta.push_back(-1);  // End of the widths; the extension fields follow.
  meta.push_back(c.boundary ? 1 : 0);
  SaveWeightArchive(*net, torch::tensor(meta, torch::kInt64), path);
}

DepthNet LoadDepthNet(const std::filesystem::path& path) {
  auto [archive, meta] = OpenWeightArchive(path, NetKind::kMultitaskDepth);
  if (meta.size() < 7) throw Error(path.string() + ": truncated network header");
  DepthNetConfig config;
  config.height = meta[2];
  config.stem_width = meta[3];
  config.num_classes = meta[4];
  if (meta[5] < 0 || meta[5] > 2) throw Error(path.string() + ": bad branch setting");
  config.branches = static_cast<DepthBranches>(meta[5]);
  const auto widths_end = std::find(meta.begin() + 6, meta.end(), int64_t{-1});
  config.widths.assign(meta.begin() + 6, widths_end);
  if (widths_end != meta.end()) {
    if (meta.end() - widths_end < 2 || (widths_end[1] != 0 && widths_end[1] != 1)) {
      throw Error(path.string() + ": bad network header extension");
    }
    config.boundary = widths_end[1] == 1;
  }
  try {
    config.Check();
  } catch (const Error& e) {
    throw Error(path.string() + ": " + e.what());
  }
  DepthNet net(config);
  try {
    net->load(archive);
  } catch (const c10::Error& e) {
    throw Error(path.string() + ": weights do not match the network (" +
                std::string(e.what_without_backtrace()).substr(0, 120) + ")");
  }
  return net;
}

int CopyMatchingWeights(const DepthNet& from, DepthNet& to) {
  torch::NoGradGuard no_grad;
  int copied = 0;
  auto copy = [&](const torch::OrderedDict<std::string, torch::Tensor>& source,
                  torch::OrderedDict<std::string, torch::Tensor> target) {
    for (auto& item : target) {
      const torch::Tensor* src = source.find(item.key());
      if (src == nullptr) continue;
      torch::Tensor& dst = item.value();
      if (src->sizes() == dst.sizes()) {
        dst.copy_(*src);
        ++copied;
      } else if (src->dim() == dst.dim() && src->dim() > 0 && src->size(0) < dst.size(0) &&
                 src->sizes().slice(1) == dst.sizes().slice(1)) {
        dst.narrow(0, 0, src->size(0)).copy_(*src);
      }
    }
  };
  copy(from->named_parameters(), to->named_parameters());
  copy(from->named_buffers(), to->named_buffers());
  return copied;
}

}  // namespace eyelevel::nn
