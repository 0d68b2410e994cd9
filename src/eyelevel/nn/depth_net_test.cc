#include "eyelevel/nn/depth_net.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "eyelevel/geometry/cubemap.h"
#include "eyelevel/geometry/sphere.h"
#include "eyelevel/nn/depth_train.h"
#include "eyelevel/nn/modules.h"
#include "eyelevel/util/error.h"
#include "eyelevel/util/temp_dir.h"
#include "eyelevel/util/test_support.h"

namespace eyelevel::nn {
namespace {

// A smooth function of the direction with three channels (continuous across the seam and the
// poles, so any seam or face-border mistake shows up as a large error).
float Field(const Eigen::Vector3d& d, int channel) {
  switch (channel) {
    case 0:
      return static_cast<float>(d.x());
    case 1:
      return static_cast<float>(d.y() + 0.5 * d.x() * d.z());
    default:
      return static_cast<float>(d.z() * d.z() - 0.3 * d.y());
  }
}

torch::Tensor EquirectField(int64_t h) {
  const int64_t w = 2 * h;
  torch::Tensor t = torch::empty({1, 3, h, w});
  auto a = t.accessor<float, 4>();
  for (int64_t y = 0; y < h; ++y) {
    for (int64_t x = 0; x < w; ++x) {
      const Eigen::Vector3d d = EquirectPixelToDirection(
          static_cast<double>(x), static_cast<double>(y), static_cast<int>(w), static_cast<int>(h));
      for (int c = 0; c < 3; ++c) a[0][c][y][x] = Field(d, c);
    }
  }
  return t;
}

torch::Tensor CubeField(int64_t f) {
  torch::Tensor t = torch::empty({6, 3, f, f});
  auto a = t.accessor<float, 4>();
  for (const CubeFace face : kCubeFaces) {
    for (int64_t v = 0; v < f; ++v) {
      for (int64_t u = 0; u < f; ++u) {
        const Eigen::Vector3d d = CubeFacePixelToDirection(
            face, static_cast<double>(u), static_cast<double>(v), static_cast<int>(f));
        for (int c = 0; c < 3; ++c) a[static_cast<int>(face)][c][v][u] = Field(d, c);
      }
    }
  }
  return t;
}

TEST(DepthNetTest, EquirectToCubeMatchesTheGeometryModule) {
  const int64_t h = 64, f = 32;
  const torch::Tensor cube = EquirectToCube(EquirectField(h), f);
  ASSERT_EQ(cube.sizes(), (std::vector<int64_t>{6, 3, f, f}));
  const torch::Tensor expected = CubeField(f);
  // Bilinear interpolation of a smooth field: errors of a fraction of one pixel's variation
  // (~2 pi / 128 per pixel), everywhere including the back face across the seam.
  EXPECT_LT((cube - expected).abs().max().item<float>(), 0.01f);
}

TEST(DepthNetTest, CubeToEquirectMatchesTheGeometryModule) {
  const int64_t h = 64, f = 32;
  const torch::Tensor equi = CubeToEquirect(CubeField(f), h);
  ASSERT_EQ(equi.sizes(), (std::vector<int64_t>{1, 3, h, 2 * h}));
  EXPECT_LT((equi - EquirectField(h)).abs().max().item<float>(), 0.01f);
}

TEST(DepthNetTest, SphericalPaddingContinuesEachFaceIntoItsNeighbours) {
  const int64_t f = 16, pad = 2;
  const torch::Tensor cube = CubeField(f);
  const torch::Tensor padded = SphericalPad(cube, pad, pad);
  ASSERT_EQ(padded.sizes(), (std::vector<int64_t>{6, 3, f + 2 * pad, f + 2 * pad}));
  // The interior is the face itself.
  EXPECT_TRUE(torch::equal(padded.narrow(2, pad, f).narrow(3, pad, f), cube));
  // Every padded pixel holds the field near its own direction (nearest neighbour on the next
  // face: within about one pixel of variation, ~pi/2/16 per pixel at most).
  auto a = padded.accessor<float, 4>();
  float worst = 0.0f;
  for (const CubeFace face : kCubeFaces) {
    for (int64_t v = -pad; v < f + pad; ++v) {
      for (int64_t u = -pad; u < f + pad; ++u) {
        const Eigen::Vector3d d = CubeFacePixelToDirection(
            face, static_cast<double>(u), static_cast<double>(v), static_cast<int>(f));
        for (int c = 0; c < 3; ++c) {
          worst = std::max(worst, std::abs(a[static_cast<int>(face)][c][v + pad][u + pad] -
                                           Field(d.normalized(), c)));
        }
      }
    }
  }
  EXPECT_LT(worst, 0.15f);
  // Without spherical padding (zeros) the border error would be the field's magnitude itself.
  const torch::Tensor zero_padded =
      torch::nn::functional::pad(cube, torch::nn::functional::PadFuncOptions({2, 2, 2, 2}));
  EXPECT_GT((zero_padded - padded).abs().max().item<float>(), 0.5f);
  // The column just right of the front face is the right face's first column (exactly).
  const torch::Tensor front_right =
      padded[static_cast<int>(CubeFace::kFront)].narrow(1, pad, f).select(2, pad + f);
  const torch::Tensor right_left = cube[static_cast<int>(CubeFace::kRight)].select(2, 0);
  EXPECT_TRUE(torch::equal(front_right, right_left));
}

TEST(DepthNetTest, BerHuOnKnownValues) {
  const torch::Tensor truth = torch::ones({1, 1, 1, 5});
  const torch::Tensor predicted =
      torch::tensor({1.0f, 2.0f, 3.0f, 10.0f, 50.0f}).view({1, 1, 1, 5});
  const torch::Tensor valid = torch::tensor({1, 1, 1, 1, 0}).view({1, 1, 1, 5});
  // |e| = 0, 1, 2, 9 (the fifth pixel is invalid); c = 9 / 5 = 1.8; the L1 part for |e| <= c,
  // (e^2 + c^2) / 2c above.
  const double c = 1.8;
  const double expected = (0.0 + 1.0 + (4.0 + c * c) / (2 * c) + (81.0 + c * c) / (2 * c)) / 4.0;
  EXPECT_NEAR(BerHuLoss(predicted, truth, valid).item<double>(), expected, 1e-5);
  // No valid pixel: zero, and still differentiable.
  const torch::Tensor p = predicted.clone().set_requires_grad(true);
  const torch::Tensor none = BerHuLoss(p, truth, torch::zeros_like(valid));
  EXPECT_EQ(none.item<double>(), 0.0);
  none.backward();
}

TEST(DepthNetTest, CrossEntropyOnKnownValues) {
  const torch::Tensor uniform = torch::zeros({1, 4, 2, 3});
  const torch::Tensor labels = torch::tensor({0, 1, 2, 3, 0, 1}, torch::kInt64).view({1, 2, 3});
  EXPECT_NEAR(SegmentationLoss(uniform, labels).item<double>(), std::log(4.0), 1e-6);
  // A confident right answer costs log(1 + 3 e^-10).
  torch::Tensor sure = torch::zeros({1, 4, 1, 1});
  sure[0][2][0][0] = 10.0f;
  const torch::Tensor two = torch::tensor({2}, torch::kInt64).view({1, 1, 1});
  EXPECT_NEAR(SegmentationLoss(sure, two).item<double>(), std::log(1.0 + 3.0 * std::exp(-10.0)),
              1e-6);
}

DepthNetConfig TinyConfig(DepthBranches branches) {
  DepthNetConfig c;
  c.height = 64;
  c.stem_width = 8;
  c.widths = {8, 12, 16, 16};
  c.branches = branches;
  return c;
}

TEST(DepthNetTest, OutputsHaveTheInputResolutionForEveryBranchSetting) {
  torch::manual_seed(1);
  for (const DepthBranches b :
       {DepthBranches::kBoth, DepthBranches::kEquirect, DepthBranches::kCubemap}) {
    DepthNet net(TinyConfig(b));
    const DepthNetOutput out = net->forward(torch::rand({2, 3, 64, 128}));
    EXPECT_EQ(out.depth.sizes(), (std::vector<int64_t>{2, 1, 64, 128})) << DepthBranchesName(b);
    EXPECT_EQ(out.labels.sizes(), (std::vector<int64_t>{2, 11, 64, 128}));
    EXPECT_EQ(out.depth_equi.defined(), b != DepthBranches::kCubemap);
    EXPECT_EQ(out.depth_cube.defined(), b != DepthBranches::kEquirect);
    EXPECT_GT(out.depth.min().item<float>(), 0.0f);
  }
}

TEST(DepthNetTest, TinyModelOverfitsTwoSamples) {
  torch::manual_seed(7);
  DepthNet net(TinyConfig(DepthBranches::kBoth));
  // Two panoramas: a smooth image each, with depth and labels that are functions of it.
  const torch::Tensor rgb = torch::rand({2, 3, 8, 16});
  const torch::Tensor image =
      torch::nn::functional::interpolate(rgb, torch::nn::functional::InterpolateFuncOptions()
                                                  .size(std::vector<int64_t>{64, 128})
                                                  .mode(torch::kBilinear)
                                                  .align_corners(false));
  const torch::Tensor depth = 1.0 + 4.0 * image.select(1, 0).unsqueeze(1);
  const torch::Tensor labels = (image.select(1, 1) * 3.0).floor().clamp(0, 2).to(torch::kInt64);
  const torch::Tensor valid = torch::ones_like(depth);
  torch::optim::Adam adam(net->parameters(), torch::optim::AdamOptions(3e-3));
  auto loss_of = [&] {
    const DepthNetOutput out = net->forward(image);
    return BerHuLoss(out.depth, depth, valid) + BerHuLoss(out.depth_equi, depth, valid) +
           BerHuLoss(out.depth_cube, depth, valid) + SegmentationLoss(out.labels, labels);
  };
  double first = 0.0, last = 0.0;
  for (int step = 0; step < 150; ++step) {
    adam.zero_grad();
    const torch::Tensor loss = loss_of();
    if (step == 0) first = loss.item<double>();
    last = loss.item<double>();
    loss.backward();
    adam.step();
    if (last < first / 10.0) break;
  }
  EXPECT_LT(last, first / 10.0) << "first " << first;
}

TEST(DepthNetTest, SaveLoadRoundTripAndWrongFilesAreRejected) {
  TempDir dir;
  torch::manual_seed(3);
  DepthNet net(TinyConfig(DepthBranches::kBoth));
  net->eval();
  const std::filesystem::path path = dir.path() / "depth.pt";
  SaveDepthNet(net, path);
  DepthNet loaded = LoadDepthNet(path);
  loaded->eval();
  EXPECT_EQ(loaded->config().widths, net->config().widths);
  const torch::Tensor x = torch::rand({1, 3, 64, 128});
  torch::NoGradGuard no_grad;
  EXPECT_TRUE(torch::equal(net->forward(x).depth, loaded->forward(x).depth));
  // An inpainting network's file is not a depth network.
  UNetConfig unet;
  unet.in_channels = 3;
  unet.widths = {8, 8};
  const std::filesystem::path other = dir.path() / "unet.pt";
  SaveUNet(PConvUNet(unet), NetKind::kDepth, other);
  EXPECT_NE(ErrorMessage([&] { LoadDepthNet(other); }).find("multitask depth"), std::string::npos);
  EXPECT_NE(ErrorMessage([&] { LoadDepthNet(dir.path() / "missing.pt"); }).find("missing.pt"),
            std::string::npos);
}

TEST(DepthNetTest, ConfigCheckRejectsBadShapes) {
  DepthNetConfig c;
  c.height = 100;
  EXPECT_NE(ErrorMessage([&] { c.Check(); }).find("multiple of 64"), std::string::npos);
  c.height = 128;
  c.stem_width = 30;
  EXPECT_NE(ErrorMessage([&] { c.Check(); }).find("stem"), std::string::npos);
  EXPECT_THROW(ParseDepthBranches("both-ish"), Error);
  EXPECT_EQ(ParseDepthBranches("cubemap"), DepthBranches::kCubemap);
}

TEST(DepthTrainTest, LearningRateIsConstantOrACosineFromLrToLrMin) {
  DepthTrainOptions o;
  o.steps = 1000;
  o.lr = 3e-4;
  EXPECT_DOUBLE_EQ(DepthLearningRate(o, 0), 3e-4);
  EXPECT_DOUBLE_EQ(DepthLearningRate(o, 999), 3e-4);
  o.lr_min = 1e-5;
  EXPECT_DOUBLE_EQ(DepthLearningRate(o, 0), 3e-4);
  EXPECT_NEAR(DepthLearningRate(o, 500), 0.5 * (3e-4 + 1e-5), 1e-12);
  EXPECT_NEAR(DepthLearningRate(o, 1000), 1e-5, 1e-12);
  for (int step = 1; step <= 1000; ++step) {
    EXPECT_LE(DepthLearningRate(o, step), DepthLearningRate(o, step - 1)) << step;
  }
}

TEST(DepthTrainTest, OptionCheckRejectsAnLrMinAboveLrAndInitWithResume) {
  DepthTrainOptions o;
  o.lr_min = 1e-3;
  EXPECT_NE(ErrorMessage([&] { o.Check(); }).find("--lr-min"), std::string::npos);
  o.lr_min = 1e-5;
  EXPECT_NO_THROW(o.Check());
  o.resume = true;
  o.init = "weights.pt";
  EXPECT_NE(ErrorMessage([&] { o.Check(); }).find("--init"), std::string::npos);
}

}  // namespace
}  // namespace eyelevel::nn
