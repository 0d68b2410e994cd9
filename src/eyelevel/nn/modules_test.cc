// Partial convolution (Liu et al. 2018) and the U-Net: mask update and renormalisation on known
// masks, a tiny network overfitting one batch, and the weight-file round trip.
#include "eyelevel/nn/modules.h"

#include <gtest/gtest.h>

#include "eyelevel/util/error.h"
#include "eyelevel/util/temp_dir.h"

namespace eyelevel::nn {
namespace {

TEST(PartialConv2d, UpdatesTheMaskAndRenormalises) {
  torch::NoGradGuard no_grad;
  PartialConv2d pc(1, 1, 3, 1);
  pc->conv->weight.fill_(1.0);
  pc->conv->bias.fill_(0.0);
  // One valid pixel at the centre of a 5x5 image: the new mask is its 3x3 neighbourhood, and
  // each output there is the single valid input renormalised by 9 / 1.
  torch::Tensor m = torch::zeros({1, 1, 5, 5});
  m[0][0][2][2] = 1.0;
  const torch::Tensor x = torch::ones({1, 1, 5, 5}) * 2.0;
  auto [out, new_m] = pc->forward(x * m, m);
  for (int y = 0; y < 5; ++y) {
    for (int xx = 0; xx < 5; ++xx) {
      const bool inside = std::abs(y - 2) <= 1 && std::abs(xx - 2) <= 1;
      EXPECT_EQ(new_m[0][0][y][xx].item<float>(), inside ? 1.0f : 0.0f) << xx << "," << y;
      EXPECT_NEAR(out[0][0][y][xx].item<float>(), inside ? 18.0f : 0.0f, 1e-5) << xx << "," << y;
    }
  }
  // A full mask: zero padding at the borders is renormalised away (constant in, constant out).
  const torch::Tensor full = torch::ones({1, 1, 5, 5});
  auto [out_full, m_full] = pc->forward(x, full);
  EXPECT_NEAR((out_full - 18.0).abs().max().item<float>(), 0.0f, 1e-4);
  EXPECT_EQ(m_full.min().item<float>(), 1.0f);
}

TEST(PartialConv2d, StridedMaskShrinksTheHole) {
  torch::NoGradGuard no_grad;
  PartialConv2d pc(2, 4, 3, 2);
  torch::Tensor m = torch::ones({1, 1, 16, 16});
  m.index_put_({0, 0, torch::indexing::Slice(4, 12), torch::indexing::Slice(4, 12)}, 0.0);
  auto [out, new_m] = pc->forward(torch::randn({1, 2, 16, 16}) * m, m);
  EXPECT_EQ(out.size(2), 8);
  // The 8x8 hole (rows/columns 4..11) becomes a 3x3 hole at half resolution: output i sees
  // inputs 2i-1..2i+1 (3x3 windows, stride 2, pad 1), all in the hole for i = 3, 4, 5.
  EXPECT_EQ((1.0 - new_m).sum().item<float>(), 9.0f);
  EXPECT_EQ(new_m[0][0][3][3].item<float>(), 0.0f);
  EXPECT_EQ(new_m[0][0][2][3].item<float>(), 1.0f);
  EXPECT_EQ(out.index({0, torch::indexing::Slice(), 3, 3}).abs().sum().item<float>(), 0.0f);
}

TEST(PConvUNet, TinyNetworkOverfitsOneBatch) {
  torch::manual_seed(3);
  UNetConfig config;
  config.in_channels = 3;
  config.out_channels = 1;
  config.widths = {8, 16, 16};
  PConvUNet net(config);
  const int64_t s = 32;
  const torch::Tensor yy = torch::arange(s).view({1, 1, s, 1}).to(torch::kFloat) / s;
  const torch::Tensor xx = torch::arange(s).view({1, 1, 1, s}).to(torch::kFloat) / s;
  const torch::Tensor target =
      (0.5 + 0.3 * torch::sin(6.0 * xx) * torch::cos(4.0 * yy)).expand({2, 1, s, s});
  torch::Tensor m = torch::ones({2, 1, s, s});
  m.index_put_(
      {torch::indexing::Slice(), 0, torch::indexing::Slice(8, 20), torch::indexing::Slice(10, 22)},
      0.0);
  const torch::Tensor x = torch::cat({target, torch::zeros_like(target), m}, 1);
  torch::optim::Adam opt(net->parameters(), torch::optim::AdamOptions(1e-2));
  double first = 0.0, last = 0.0;
  for (int step = 0; step < 200; ++step) {
    opt.zero_grad();
    const torch::Tensor loss = (net->forward(x, m) - target).abs().mean();
    loss.backward();
    opt.step();
    if (step == 0) first = loss.item<double>();
    last = loss.item<double>();
  }
  EXPECT_LT(last * 10.0, first) << "first " << first << " last " << last;
}

TEST(WeightFiles, RoundTripAndKindCheck) {
  TempDir dir;
  torch::manual_seed(1);
  UNetConfig config;
  config.in_channels = 5;
  config.out_channels = 3;
  config.widths = {8, 8};
  PConvUNet net(config);
  net->eval();
  const std::filesystem::path path = dir.path() / "color.pt";
  SaveUNet(net, NetKind::kColor, path);
  PConvUNet loaded = LoadUNet(path, NetKind::kColor);
  loaded->eval();
  torch::NoGradGuard no_grad;
  const torch::Tensor x = torch::randn({1, 5, 16, 16});
  const torch::Tensor m = (torch::rand({1, 1, 16, 16}) > 0.3).to(torch::kFloat);
  EXPECT_TRUE(torch::equal(net->forward(x, m), loaded->forward(x, m)));
  EXPECT_THROW(LoadUNet(path, NetKind::kDepth), Error);
  EXPECT_THROW(LoadUNet(dir.path() / "missing.pt", NetKind::kDepth), Error);
}

}  // namespace
}  // namespace eyelevel::nn
