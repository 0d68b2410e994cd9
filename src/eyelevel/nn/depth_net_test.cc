#include "eyelevel/nn/depth_net.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <limits>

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

TEST(DepthNetTest, ScaleInvariantLogLossOnKnownValues) {
  const torch::Tensor truth = torch::full({2, 1, 2, 2}, 3.0f);
  // Image 0: twice the truth everywhere (a pure scale error); image 1: exact except one pixel
  // e times too far, and one invalid pixel with a wild prediction.
  torch::Tensor predicted = truth.clone();
  predicted[0].mul_(2.0f);
  predicted[1][0][0][0] = 3.0f * static_cast<float>(std::exp(1.0));
  predicted[1][0][1][1] = 1000.0f;
  torch::Tensor valid = torch::ones_like(truth);
  valid[1][0][1][1] = 0.0f;
  const double l2 = std::log(2.0);
  // Image 0: g = log 2 on 4 pixels: sqrt(l2^2 - 0.85 l2^2). Image 1: g = (1, 0, 0) over the 3
  // valid pixels: sqrt(1/3 - 0.85 / 9).
  const double expected =
      0.5 * (std::sqrt(0.15 * l2 * l2 + 1e-8) + std::sqrt(1.0 / 3.0 - 0.85 / 9.0 + 1e-8));
  EXPECT_NEAR(ScaleInvariantLogLoss(predicted, truth, valid).item<double>(), expected, 1e-5);
  // lambda = 1: a pure scale error costs nothing.
  const torch::Tensor scaled = truth * 7.0;
  EXPECT_NEAR(ScaleInvariantLogLoss(scaled, truth, torch::ones_like(truth), 1.0).item<double>(),
              0.0, 1e-3);
  // No valid pixel: zero and differentiable.
  const torch::Tensor p = predicted.clone().set_requires_grad(true);
  const torch::Tensor none = ScaleInvariantLogLoss(p, truth, torch::zeros_like(valid));
  EXPECT_EQ(none.item<double>(), 0.0);
  none.backward();
  EXPECT_EQ(p.grad().abs().sum().item<double>(), 0.0);
}

TEST(DepthNetTest, GradientMatchingLossOnKnownValues) {
  const torch::Tensor truth = torch::ones({1, 1, 4, 4});
  // A scaled copy of the truth has the same log-depth gradients: zero loss at every scale.
  EXPECT_NEAR(GradientMatchingLoss(truth * 5.0, truth, torch::ones_like(truth)).item<double>(), 0.0,
              1e-6);
  // Column 3 is e times too far: one horizontal pair per row is off by 1 in log depth, out of
  // 4 x 3 horizontal + 3 x 4 vertical valid pairs: 4 / 24 at the full scale.
  torch::Tensor predicted = truth.clone();
  predicted.select(3, 3).fill_(static_cast<float>(std::exp(1.0)));
  EXPECT_NEAR(GradientMatchingLoss(predicted, truth, torch::ones_like(truth), 1).item<double>(),
              4.0 / 24.0, 1e-5);
  // The second scale sees columns 0 and 2 only (equal): still 4 / 24.
  EXPECT_NEAR(GradientMatchingLoss(predicted, truth, torch::ones_like(truth), 2).item<double>(),
              4.0 / 24.0, 1e-5);
  // Invalid pixels break their pairs: with column 3 invalid nothing is wrong.
  torch::Tensor valid = torch::ones_like(truth);
  valid.select(3, 3).fill_(0.0f);
  EXPECT_NEAR(GradientMatchingLoss(predicted, truth, valid, 1).item<double>(), 0.0, 1e-6);
}

TEST(DepthNetTest, BoundaryLossWeighsThePositivesByTheirRarity) {
  const torch::Tensor logits = torch::zeros({1, 1, 2, 2});
  const torch::Tensor targets = torch::tensor({1.0f, 0.0f, 0.0f, 0.0f}).view({1, 1, 2, 2});
  // Every pixel costs log 2 at logit 0; the one positive weighs 3 / 1 = 3: (3 + 3) log 2 / 4.
  EXPECT_NEAR(BoundaryLoss(logits, targets).item<double>(), 1.5 * std::log(2.0), 1e-6);
  // The weight is capped.
  EXPECT_NEAR(BoundaryLoss(logits, targets, 2.0).item<double>(), 1.25 * std::log(2.0), 1e-6);
  // Confident right answers cost almost nothing.
  const torch::Tensor sure = (targets * 2.0 - 1.0) * 20.0;
  EXPECT_LT(BoundaryLoss(sure, targets).item<double>(), 1e-6);
}

TEST(DepthNetTest, BoundaryHeadHasTheInputResolutionAndRoundTrips) {
  TempDir dir;
  torch::manual_seed(5);
  for (const DepthBranches b :
       {DepthBranches::kBoth, DepthBranches::kEquirect, DepthBranches::kCubemap}) {
    DepthNetConfig c = TinyConfig(b);
    c.boundary = true;
    DepthNet net(c);
    net->eval();
    const torch::Tensor x = torch::rand({1, 3, 64, 128});
    torch::NoGradGuard no_grad;
    const DepthNetOutput out = net->forward(x);
    ASSERT_TRUE(out.boundary.defined()) << DepthBranchesName(b);
    EXPECT_EQ(out.boundary.sizes(), (std::vector<int64_t>{1, 1, 64, 128}));
    // It starts near its prior (5% boundary pixels).
    EXPECT_NEAR(torch::sigmoid(out.boundary).mean().item<double>(), 0.05, 0.04);
    const std::filesystem::path path = dir.path() / (DepthBranchesName(b) + ".pt");
    SaveDepthNet(net, path);
    DepthNet loaded = LoadDepthNet(path);
    loaded->eval();
    EXPECT_TRUE(loaded->config().boundary);
    EXPECT_TRUE(torch::equal(loaded->forward(x).boundary, out.boundary));
  }
  // Without the head there is no boundary output, and the flag round-trips as false.
  DepthNet v1(TinyConfig(DepthBranches::kBoth));
  EXPECT_FALSE(v1->forward(torch::rand({1, 3, 64, 128})).boundary.defined());
  SaveDepthNet(v1, dir.path() / "v1.pt");
  EXPECT_FALSE(LoadDepthNet(dir.path() / "v1.pt")->config().boundary);
}

TEST(DepthNetTest, CopyMatchingWeightsKeepsEveryWeightAcrossHeightsAndAnAddedHead) {
  torch::manual_seed(11);
  DepthNet from(TinyConfig(DepthBranches::kBoth));
  DepthNetConfig c = TinyConfig(DepthBranches::kBoth);
  c.height = 128;
  c.boundary = true;
  DepthNet to(c);
  const int copied = CopyMatchingWeights(from, to);
  // All but the equirect depth head's weight and bias (which gained a plane) are copied whole.
  const int total = static_cast<int>(to->named_parameters().size() + to->named_buffers().size());
  EXPECT_EQ(copied, total - 2);
  // (The dictionaries must outlive the pointers find() returns into them.)
  const auto from_params = from->named_parameters();
  const auto to_params = to->named_parameters();
  const torch::Tensor* w_from = from_params.find("equi_depth.head.conv.weight");
  const torch::Tensor* w_to = to_params.find("equi_depth.head.conv.weight");
  ASSERT_NE(w_from, nullptr);
  ASSERT_NE(w_to, nullptr);
  EXPECT_TRUE(torch::equal(w_to->narrow(0, 0, 1), *w_from));
  // The same weights at a height the other was not built for give the same depth where the two
  // see the same thing: a constant image.
  from->eval();
  DepthNetConfig same = TinyConfig(DepthBranches::kBoth);
  same.height = 128;
  DepthNet to_v1(same);
  EXPECT_EQ(CopyMatchingWeights(from, to_v1),
            static_cast<int>(to_v1->named_parameters().size() + to_v1->named_buffers().size()));
  to_v1->eval();
  torch::NoGradGuard no_grad;
  const float small = from->forward(torch::full({1, 3, 64, 128}, 0.4f)).depth.mean().item<float>();
  const float large =
      to_v1->forward(torch::full({1, 3, 128, 256}, 0.4f)).depth.mean().item<float>();
  EXPECT_NEAR(large, small, 0.05f * small);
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

TEST(DepthTrainTest, BoundaryTargetsOfTwoPlanesAndTheSky) {
  // 8 x 16: sky in rows 0-1; below, a plane at 2 m on columns 0-7 and one at 4 m on 8-15
  // (disparity 0.5 vs 0.25: a discontinuity), and one invalid pixel.
  const int h = 8, w = 16;
  std::vector<float> depth(static_cast<size_t>(w * h));
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      depth[static_cast<size_t>(y * w + x)] =
          y < 2 ? std::numeric_limits<float>::infinity() : (x < 8 ? 2.0f : 4.0f);
    }
  }
  depth[static_cast<size_t>(5 * w + 4)] = std::numeric_limits<float>::quiet_NaN();
  const std::vector<uint8_t> t = BoundaryTargets(depth, h);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      // Rows 1 and 2 meet the sky; columns 7 | 8 and 15 | 0 (across the seam) meet each other.
      const bool expected = y == 1 || y == 2 || (y >= 2 && (x == 7 || x == 8 || x == 15 || x == 0));
      EXPECT_EQ(t[static_cast<size_t>(y * w + x)], expected ? 1 : 0) << x << "," << y;
    }
  }
  // A smooth slope (every neighbour within 1%) and a small jump far away are no boundary.
  std::vector<float> slope(static_cast<size_t>(w * h));
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      slope[static_cast<size_t>(y * w + x)] = x < 8 ? 2.0f + 0.01f * x : 60.0f + 9.0f * (x >= 12);
    }
  }
  slope[7] = 2.07f;
  const std::vector<uint8_t> none = BoundaryTargets(slope, h);
  // Columns 7 | 8 jump from 2.07 m to 60 m: a boundary; 60 | 69 m is 0.0022 / m: none.
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const bool expected = x == 7 || x == 8 || x == 15 || x == 0;
      EXPECT_EQ(none[static_cast<size_t>(y * w + x)], expected ? 1 : 0) << x << "," << y;
    }
  }
}

TEST(DepthTrainTest, TiltAugmentationKeepsDepthAndLabelsTogetherAndZeroTiltChangesNothing) {
  const int h = 32, w = 64;
  DepthSample s;
  s.rgb.resize(static_cast<size_t>(w * h * 3));
  s.depth_m.resize(static_cast<size_t>(w * h));
  s.labels.resize(s.depth_m.size());
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const size_t i = static_cast<size_t>(y * w + x);
      s.depth_m[i] = 1.0f + static_cast<float>(i);  // Unique per pixel.
      s.labels[i] = static_cast<uint8_t>(i % 11);
      for (int c = 0; c < 3; ++c) s.rgb[3 * i + c] = static_cast<uint8_t>((x * 4 + c * 50) % 256);
    }
  }
  DepthSample plain = s, zero = s;
  AugmentDepthSample(plain, h, 42);
  AugmentDepthSample(zero, h, 42, DepthAugmentOptions{});
  EXPECT_EQ(plain.rgb, zero.rgb);
  EXPECT_EQ(plain.depth_m, zero.depth_m);
  DepthSample tilted = s;
  AugmentDepthSample(tilted, h, 42, DepthAugmentOptions{.max_tilt_deg = 10.0, .max_noise = 0.0});
  EXPECT_NE(tilted.depth_m, plain.depth_m);
  // Depth and label of every pixel come from one and the same source pixel.
  int moved = 0;
  for (size_t i = 0; i < tilted.depth_m.size(); ++i) {
    const auto source = static_cast<size_t>(std::lround(tilted.depth_m[i] - 1.0f));
    ASSERT_LT(source, s.labels.size());
    EXPECT_EQ(tilted.labels[i], s.labels[source]);
    // A tilt of at most 10 degrees moves no pixel near the equator by more than ~10 degrees of
    // latitude (a 64 x 32 map has 5.6 degrees per row).
    const int y = static_cast<int>(i) / w, sy = static_cast<int>(source) / w;
    if (y > 8 && y < 24) {
      EXPECT_LE(std::abs(y - sy), 3) << i;
    }
    moved += source != i;
  }
  EXPECT_GT(moved, 0);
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
  // Warm-up: the cosine schedule times a linear ramp over the first 100 steps.
  const auto cosine = [&](int step) {
    return 1e-5 + 0.5 * (3e-4 - 1e-5) * (1.0 + std::cos(M_PI * step / 1000.0));
  };
  o.warmup_steps = 100;
  EXPECT_NEAR(DepthLearningRate(o, 0), cosine(0) / 100.0, 1e-12);
  EXPECT_NEAR(DepthLearningRate(o, 49), cosine(49) * 0.5, 1e-12);
  EXPECT_NEAR(DepthLearningRate(o, 100), cosine(100), 1e-12);
  o.warmup_steps = -1;
  EXPECT_NE(ErrorMessage([&] { o.Check(); }).find("--warmup-steps"), std::string::npos);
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
