#include "eyelevel/nn/depth_inference.h"

#include <cstring>

#include "eyelevel/nn/depth_net.h"
#include "eyelevel/nn/modules.h"
#include "eyelevel/util/error.h"
#include "eyelevel/util/threads.h"

namespace eyelevel {

struct DepthNetwork::Impl {
  nn::DepthNet net{nullptr};
};

DepthNetwork::DepthNetwork(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
DepthNetwork::~DepthNetwork() = default;

std::unique_ptr<DepthNetwork> DepthNetwork::Load(const std::filesystem::path& path) {
  torch::set_num_threads(NumThreads());
  auto impl = std::make_unique<Impl>();
  impl->net = nn::LoadDepthNet(path);
  impl->net->eval();
  return std::unique_ptr<DepthNetwork>(new DepthNetwork(std::move(impl)));
}

int DepthNetwork::input_height() const { return static_cast<int>(impl_->net->config().height); }
int DepthNetwork::num_classes() const { return static_cast<int>(impl_->net->config().num_classes); }
std::string DepthNetwork::branches() const {
  return nn::DepthBranchesName(impl_->net->config().branches);
}
int64_t DepthNetwork::num_parameters() const { return nn::CountParameters(*impl_->net); }
bool DepthNetwork::has_boundary() const { return impl_->net->config().boundary; }

void DepthNetwork::Run(const float* rgb, float* depth_m, uint8_t* labels, float* boundary) const {
  torch::InferenceMode guard;
  const int64_t h = input_height(), w = input_width();
  // HWC interleaved -> 1 x 3 x H x W.
  const torch::Tensor x =
      torch::from_blob(const_cast<float*>(rgb), {1, h, w, 3}).permute({0, 3, 1, 2}).contiguous();
  const nn::DepthNetOutput out = impl_->net->forward(x);
  const torch::Tensor depth = out.depth.contiguous();
  EL_CHECK_EQ(depth.numel(), h * w);
  std::memcpy(depth_m, depth.data_ptr<float>(), sizeof(float) * static_cast<size_t>(h * w));
  const torch::Tensor classes = out.labels.argmax(1).to(torch::kUInt8).contiguous();
  std::memcpy(labels, classes.data_ptr<uint8_t>(), static_cast<size_t>(h * w));
  if (boundary != nullptr && out.boundary.defined()) {
    const torch::Tensor p = torch::sigmoid(out.boundary).contiguous();
    std::memcpy(boundary, p.data_ptr<float>(), sizeof(float) * static_cast<size_t>(h * w));
  }
}

}  // namespace eyelevel
