#include "eyelevel/nn/depth_train.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <random>

#include <Eigen/Geometry>
#include <opencv2/imgproc.hpp>

#include "eyelevel/geometry/sphere.h"
#include "eyelevel/image/io.h"
#include "eyelevel/metrics/depth_metrics.h"
#include "eyelevel/nn/depth_net.h"
#include "eyelevel/nn/modules.h"
#include "eyelevel/util/error.h"
#include "eyelevel/util/fs.h"
#include "eyelevel/util/log.h"
#include "eyelevel/util/threads.h"

namespace eyelevel {
namespace {

namespace fs = std::filesystem;

// Resamples one view to height x 2 height.
DepthSample Downsample(const ColorImage& color, const DepthMap& depth, const LabelMap& labels,
                       int height) {
  const int width = 2 * height;
  const ImageF srgb = ConvertEncoding(color, ColorEncoding::kSrgb).rgb;
  DepthSample s;
  cv::Mat src(srgb.height(), srgb.width(), CV_32FC3, const_cast<float*>(srgb.data()));
  cv::Mat small;
  cv::resize(src, small, cv::Size(width, height), 0, 0, cv::INTER_AREA);
  s.rgb.resize(static_cast<size_t>(width) * height * 3);
  const float* p = small.ptr<float>(0);
  for (size_t i = 0; i < s.rgb.size(); ++i) {
    s.rgb[i] = static_cast<uint8_t>(std::lround(std::clamp(p[i], 0.0f, 1.0f) * 255.0f));
  }
  // Nearest pixel (the centre of each block) for depth and labels.
  s.depth_m.resize(static_cast<size_t>(width) * height);
  s.labels.resize(s.depth_m.size());
  for (int y = 0; y < height; ++y) {
    const int sy =
        std::min(depth.height() - 1, static_cast<int>((y + 0.5) * depth.height() / height));
    for (int x = 0; x < width; ++x) {
      const int sx =
          std::min(depth.width() - 1, static_cast<int>((x + 0.5) * depth.width() / width));
      s.depth_m[static_cast<size_t>(y) * width + x] = depth.at(sx, sy);
      s.labels[static_cast<size_t>(y) * width + x] = labels.at(sx, sy);
    }
  }
  return s;
}

struct Batch {
  torch::Tensor rgb;       // N x 3 x H x W in [0, 1].
  torch::Tensor depth;     // N x 1 x H x W metres (0 where invalid).
  torch::Tensor valid;     // N x 1 x H x W.
  torch::Tensor labels;    // N x H x W int64.
  torch::Tensor boundary;  // N x 1 x H x W of 0 / 1 (BoundaryTargets), when asked for.
};

Batch MakeBatch(const std::vector<const DepthSample*>& samples, int height,
                const torch::Device& device, bool boundary) {
  const int64_t w = 2 * height, n = static_cast<int64_t>(samples.size());
  const int64_t plane = w * height;
  Batch b;
  b.rgb = torch::empty({n, 3, height, w});
  b.depth = torch::empty({n, 1, height, w});
  b.valid = torch::empty({n, 1, height, w});
  b.labels = torch::empty({n, height, w}, torch::kInt64);
  if (boundary) b.boundary = torch::empty({n, 1, height, w});
  for (int64_t k = 0; k < n; ++k) {
    const DepthSample& s = *samples[static_cast<size_t>(k)];
    float* rgb = b.rgb.data_ptr<float>() + k * 3 * plane;
    float* d = b.depth.data_ptr<float>() + k * plane;
    float* v = b.valid.data_ptr<float>() + k * plane;
    int64_t* l = b.labels.data_ptr<int64_t>() + k * plane;
    for (int64_t i = 0; i < plane; ++i) {
      for (int c = 0; c < 3; ++c)
        rgb[c * plane + i] = s.rgb[static_cast<size_t>(3 * i + c)] / 255.0f;
      const float depth = s.depth_m[static_cast<size_t>(i)];
      const bool ok = std::isfinite(depth) && depth > 0.0f;
      d[i] = ok ? std::clamp(depth, 0.05f, 200.0f) : 0.0f;
      v[i] = ok ? 1.0f : 0.0f;
      l[i] = s.labels[static_cast<size_t>(i)];
    }
    if (boundary) {
      const std::vector<uint8_t> targets = BoundaryTargets(s.depth_m, height);
      float* t = b.boundary.data_ptr<float>() + k * plane;
      for (int64_t i = 0; i < plane; ++i) t[i] = targets[static_cast<size_t>(i)];
    }
  }
  b.rgb = b.rgb.to(device);
  b.depth = b.depth.to(device);
  b.valid = b.valid.to(device);
  b.labels = b.labels.to(device);
  if (boundary) b.boundary = b.boundary.to(device);
  return b;
}

torch::Tensor TotalLoss(const nn::DepthNetOutput& out, const Batch& b, const DepthTrainOptions& o) {
  // The paper's losses: BerHu on depth, cross-entropy on the classes.
  torch::Tensor loss =
      nn::BerHuLoss(out.depth, b.depth, b.valid) + nn::SegmentationLoss(out.labels, b.labels);
  // Each branch's own depth head is supervised too when the two are fused.
  if (out.depth_equi.defined() && out.depth_cube.defined()) {
    loss = loss + o.aux_weight * (nn::BerHuLoss(out.depth_equi, b.depth, b.valid) +
                                  nn::BerHuLoss(out.depth_cube, b.depth, b.valid));
  }
  // v2: structure (scale-invariant values, depth edges where the truth has them).
  if (o.silog_weight > 0.0) {
    loss = loss + o.silog_weight * nn::ScaleInvariantLogLoss(out.depth, b.depth, b.valid);
  }
  if (o.gradient_weight > 0.0) {
    loss = loss + o.gradient_weight * nn::GradientMatchingLoss(out.depth, b.depth, b.valid);
  }
  if (out.boundary.defined() && b.boundary.defined() && o.boundary_weight > 0.0) {
    loss = loss + o.boundary_weight * nn::BoundaryLoss(out.boundary, b.boundary);
  }
  return loss;
}

DepthValidation Validate(nn::DepthNet& net, const std::vector<DepthSample>& val, int height,
                         int max_views, const torch::Device& device) {
  net->eval();
  torch::NoGradGuard no_grad;
  DepthErrorSums sums;
  int64_t correct = 0, total = 0;
  int64_t boundary_hits = 0, boundary_predicted = 0, boundary_true = 0;
  const bool boundary = net->config().boundary;
  const int64_t w = 2 * height;
  const size_t count = std::min(val.size(), static_cast<size_t>(max_views));
  for (size_t i = 0; i < count; i += 4) {
    std::vector<const DepthSample*> group;
    for (size_t j = i; j < std::min(count, i + 4); ++j) group.push_back(&val[j]);
    const Batch b = MakeBatch(group, height, device, boundary);
    const nn::DepthNetOutput out = net->forward(b.rgb);
    if (boundary) {
      const torch::Tensor p = (out.boundary > 0.0).to(torch::kCPU);
      const torch::Tensor t = (b.boundary > 0.5).to(torch::kCPU);
      boundary_hits += (p & t).sum().item<int64_t>();
      boundary_predicted += p.sum().item<int64_t>();
      boundary_true += t.sum().item<int64_t>();
    }
    const torch::Tensor depth = out.depth.to(torch::kCPU).contiguous();
    const torch::Tensor pred = out.labels.argmax(1).to(torch::kCPU);
    correct += (pred == b.labels.to(torch::kCPU)).sum().item<int64_t>();
    total += pred.numel();
    for (size_t k = 0; k < group.size(); ++k) {
      DepthMap p(static_cast<int>(w), height, 1), t(static_cast<int>(w), height, 1);
      std::copy_n(depth.data_ptr<float>() + static_cast<int64_t>(k) * w * height, w * height,
                  p.data());
      std::copy(group[k]->depth_m.begin(), group[k]->depth_m.end(), t.data());
      sums.Add(p, t);
    }
  }
  net->train();
  const DepthMetrics m = FinishDepthMetrics(sums);
  DepthValidation v;
  v.abs_rel = m.abs_rel;
  v.rmse = m.rmse;
  v.rmse_log = m.rmse_log;
  v.delta1 = m.delta1;
  v.delta2 = m.delta2;
  v.delta3 = m.delta3;
  v.label_accuracy = total > 0 ? static_cast<double>(correct) / static_cast<double>(total) : 0.0;
  if (boundary_predicted > 0) {
    v.boundary_precision = static_cast<double>(boundary_hits) / boundary_predicted;
  }
  if (boundary_true > 0) v.boundary_recall = static_cast<double>(boundary_hits) / boundary_true;
  return v;
}

}  // namespace

DepthDataSet LoadDepthDataSet(const fs::path& data_dir, int height, int val_scenes,
                              int max_scenes) {
  if (!fs::is_directory(data_dir)) {
    throw Error(data_dir.string() + ": training data folder does not exist");
  }
  std::vector<fs::path> scenes;
  for (const auto& e : fs::directory_iterator(data_dir)) {
    if (e.is_directory() && fs::exists(e.path() / "meta.json")) scenes.push_back(e.path());
  }
  std::sort(scenes.begin(), scenes.end());
  if (max_scenes > 0 && static_cast<int>(scenes.size()) > max_scenes) scenes.resize(max_scenes);
  if (val_scenes > 0 && scenes.size() < 2) {
    throw Error(data_dir.string() + ": needs at least 2 scene folders from `eyelevel synth`");
  }
  if (scenes.empty()) {
    throw Error(data_dir.string() + ": holds no scene folders from `eyelevel synth`");
  }
  const int held_out =
      val_scenes <= 0 ? 0 : std::clamp(val_scenes, 1, static_cast<int>(scenes.size()) - 1);
  DepthDataSet set;
  set.height = height;
  set.val_scenes = held_out;
  set.train_scenes = static_cast<int>(scenes.size()) - held_out;
  struct Job {
    fs::path view;
    std::string family;
    bool val;
  };
  std::vector<Job> jobs;
  for (size_t i = 0; i < scenes.size(); ++i) {
    std::vector<fs::path> views;
    for (const auto& e : fs::directory_iterator(scenes[i])) {
      if (e.is_directory() && fs::exists(e.path() / "rgb.png")) views.push_back(e.path());
    }
    std::sort(views.begin(), views.end());
    const std::string name = scenes[i].filename().string();
    const std::string family = name.substr(name.find('_') + 1);
    for (const fs::path& v : views) {
      jobs.push_back({v, family, static_cast<int>(i) >= set.train_scenes});
    }
  }
  if (jobs.empty()) throw Error(data_dir.string() + ": no views (rgb.png) found");
  std::vector<DepthSample> samples(jobs.size());
  ParallelFor(0, static_cast<int64_t>(jobs.size()), [&](int64_t i) {
    const Job& j = jobs[static_cast<size_t>(i)];
    samples[static_cast<size_t>(i)] =
        Downsample(ReadColor(j.view / "rgb.png"), ReadDepth(j.view / "depth.exr"),
                   ReadLabels(j.view / "labels.png"), height);
    samples[static_cast<size_t>(i)].family = j.family;
  });
  for (size_t i = 0; i < jobs.size(); ++i) {
    (jobs[i].val ? set.val : set.train).push_back(std::move(samples[i]));
  }
  return set;
}

namespace {

// Rotates the sphere of a sample by pitch (about the x axis) then roll (about the z axis): every
// output pixel takes the input at the direction it had before the rotation.
void TiltDepthSample(DepthSample& s, int height, double pitch_rad, double roll_rad) {
  const int w = 2 * height;
  const Eigen::Matrix3d rotation = (Eigen::AngleAxisd(roll_rad, Eigen::Vector3d::UnitZ()) *
                                    Eigen::AngleAxisd(pitch_rad, Eigen::Vector3d::UnitX()))
                                       .toRotationMatrix();
  const Eigen::Matrix3d inverse = rotation.transpose();
  const DepthSample src = s;
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < w; ++x) {
      const Eigen::Vector3d d = inverse * EquirectPixelToDirection(x, y, w, height);
      const PixelCoord p = DirectionToEquirectPixel(d, w, height);
      const size_t o = static_cast<size_t>(y) * w + x;
      // Nearest for depth and labels (never blend across an edge).
      const int nx = (static_cast<int>(std::lround(p.x)) % w + w) % w;
      const int ny = std::clamp(static_cast<int>(std::lround(p.y)), 0, height - 1);
      const size_t n = static_cast<size_t>(ny) * w + nx;
      s.depth_m[o] = src.depth_m[n];
      s.labels[o] = src.labels[n];
      // Bilinear for colour, wrapping in x, clamped in y.
      const double fx = std::floor(p.x), fy = std::floor(p.y);
      const double ax = p.x - fx, ay = p.y - fy;
      const int x0 = (static_cast<int>(fx) % w + w) % w, x1 = (x0 + 1) % w;
      const int y0 = std::clamp(static_cast<int>(fy), 0, height - 1);
      const int y1 = std::clamp(static_cast<int>(fy) + 1, 0, height - 1);
      for (int c = 0; c < 3; ++c) {
        auto at = [&](int xx, int yy) {
          return static_cast<double>(src.rgb[(static_cast<size_t>(yy) * w + xx) * 3 + c]);
        };
        const double v = (1 - ay) * ((1 - ax) * at(x0, y0) + ax * at(x1, y0)) +
                         ay * ((1 - ax) * at(x0, y1) + ax * at(x1, y1));
        s.rgb[o * 3 + c] = static_cast<uint8_t>(std::lround(std::clamp(v, 0.0, 255.0)));
      }
    }
  }
}

}  // namespace

std::vector<uint8_t> BoundaryTargets(const std::vector<float>& depth_m, int height,
                                     const BoundaryTargetOptions& options) {
  const int w = 2 * height;
  EL_CHECK_EQ(depth_m.size(), static_cast<size_t>(w) * height);
  std::vector<uint8_t> out(depth_m.size(), 0);
  auto is_edge = [&](float a, float b) {
    if (std::isnan(a) || std::isnan(b)) return false;
    const bool sky_a = std::isinf(a), sky_b = std::isinf(b);
    if (sky_a || sky_b) return sky_a != sky_b;
    const double da = 1.0 / a, db = 1.0 / b;
    const double jump = std::abs(da - db);
    return jump > options.min_disparity_jump * std::max(da, db) && jump > options.min_disparity_abs;
  };
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < w; ++x) {
      const size_t i = static_cast<size_t>(y) * w + x;
      const size_t right = static_cast<size_t>(y) * w + (x + 1) % w;
      if (is_edge(depth_m[i], depth_m[right])) out[i] = out[right] = 1;
      if (y + 1 < height) {
        const size_t down = i + static_cast<size_t>(w);
        if (is_edge(depth_m[i], depth_m[down])) out[i] = out[down] = 1;
      }
    }
  }
  return out;
}

void AugmentDepthSample(DepthSample& s, int height, uint64_t seed,
                        const DepthAugmentOptions& extra) {
  const int w = 2 * height;
  std::mt19937_64 rng(seed);
  std::uniform_int_distribution<int> shift_dist(0, w - 1);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const int shift = shift_dist(rng);
  const bool mirror = unit(rng) < 0.5;
  // Yaw and mirror: a permutation of the columns (both keep the sphere's geometry).
  auto remap = [&](auto& values, int channels) {
    auto copy = values;
    for (int y = 0; y < height; ++y) {
      for (int x = 0; x < w; ++x) {
        int sx = (x + shift) % w;
        if (mirror) sx = w - 1 - sx;
        for (int c = 0; c < channels; ++c) {
          values[(static_cast<size_t>(y) * w + x) * channels + c] =
              copy[(static_cast<size_t>(y) * w + sx) * channels + c];
        }
      }
    }
  };
  remap(s.rgb, 3);
  remap(s.depth_m, 1);
  remap(s.labels, 1);
  // Exposure, per-channel white balance and contrast.
  const double exposure = std::exp(std::log(0.7) + unit(rng) * (std::log(1.4) - std::log(0.7)));
  double gain[3];
  for (double& g : gain) g = 0.92 + 0.16 * unit(rng);
  const double contrast = 0.8 + 0.4 * unit(rng);
  for (size_t i = 0; i < s.rgb.size(); ++i) {
    const double v = s.rgb[i] / 255.0 * exposure * gain[i % 3];
    const double c = 0.5 + (v - 0.5) * contrast;
    s.rgb[i] = static_cast<uint8_t>(std::lround(std::clamp(c, 0.0, 1.0) * 255.0));
  }
  // The v2 extras draw from their own stream, so the v1 augmentations of a seed stay the same.
  std::mt19937_64 extra_rng(seed ^ 0x9e3779b97f4a7c15ULL);
  std::uniform_real_distribution<double> signed_unit(-1.0, 1.0);
  if (extra.max_tilt_deg > 0.0) {
    const double pitch = signed_unit(extra_rng) * extra.max_tilt_deg * M_PI / 180.0;
    const double roll = signed_unit(extra_rng) * extra.max_tilt_deg * M_PI / 180.0;
    TiltDepthSample(s, height, pitch, roll);
  }
  if (extra.max_noise > 0.0) {
    std::normal_distribution<double> gauss(0.0, 1.0);
    const double sigma = 0.5 * (signed_unit(extra_rng) + 1.0) * extra.max_noise * 255.0;
    for (uint8_t& v : s.rgb) {
      v = static_cast<uint8_t>(std::lround(std::clamp(v + sigma * gauss(extra_rng), 0.0, 255.0)));
    }
  }
}

void DepthTrainOptions::Check() const {
  nn::ParseDepthBranches(branches);
  if (height <= 0 || height % 64 != 0) {
    throw Error("--height must be a positive multiple of 64 (got " + std::to_string(height) + ")");
  }
  if (steps < 1) throw Error("--steps must be >= 1");
  if (batch < 1 || batch > 64) throw Error("--batch must be in [1, 64]");
  if (!(lr > 0.0 && lr < 1.0)) throw Error("--lr must be in (0, 1)");
  if (lr_min >= 0.0 && !(lr_min <= lr)) throw Error("--lr-min must be <= --lr");
  if (resume && !init.empty()) throw Error("--init and --resume exclude each other");
  if (val_every < 1) throw Error("--val-every must be >= 1");
  if (warmup_steps < 0) throw Error("--warmup-steps must be >= 0");
  if (max_val_views < 1) throw Error("--val-views must be >= 1");
  if (!(aux_weight >= 0.0)) throw Error("--aux-weight must be >= 0");
  if (!(silog_weight >= 0.0)) throw Error("--silog-weight must be >= 0");
  if (!(gradient_weight >= 0.0)) throw Error("--gradient-weight must be >= 0");
  if (!(boundary_weight >= 0.0)) throw Error("--boundary-weight must be >= 0");
  if (!(augment.max_tilt_deg >= 0.0 && augment.max_tilt_deg <= 20.0)) {
    throw Error("--max-tilt-deg must be in [0, 20]");
  }
  if (!(augment.max_noise >= 0.0 && augment.max_noise <= 0.2)) {
    throw Error("--max-noise must be in [0, 0.2]");
  }
  if (!val_data_dir.empty() && val_data_dir == data_dir) {
    throw Error("--val-data must not be the training folder");
  }
}

double DepthLearningRate(const DepthTrainOptions& options, int64_t step) {
  const double warmup =
      step < options.warmup_steps ? static_cast<double>(step + 1) / options.warmup_steps : 1.0;
  if (options.lr_min < 0.0) return warmup * options.lr;
  const double t = std::clamp(static_cast<double>(step) / options.steps, 0.0, 1.0);
  return warmup *
         (options.lr_min + 0.5 * (options.lr - options.lr_min) * (1.0 + std::cos(M_PI * t)));
}

DepthTrainReport RunDepthTraining(const DepthTrainOptions& options) {
  DepthTrainOptions o = options;
  o.Check();
  if (o.work_dir.empty()) o.work_dir = o.output.string() + ".work";
  fs::create_directories(o.work_dir);
  if (o.output.has_parent_path()) fs::create_directories(o.output.parent_path());
  torch::set_num_threads(NumThreads());
  const torch::Device device = torch::cuda::is_available() ? torch::kCUDA : torch::kCPU;
  DepthTrainReport report;
  report.device = device.is_cuda() ? "cuda" : "cpu";

  const auto t_load = std::chrono::steady_clock::now();
  DepthDataSet data = LoadDepthDataSet(o.data_dir, o.height,
                                       o.val_data_dir.empty() ? o.val_scenes : 0, o.max_scenes);
  if (!o.val_data_dir.empty()) {
    DepthDataSet val = LoadDepthDataSet(o.val_data_dir, o.height, 0);
    data.val = std::move(val.train);
    data.val_scenes = val.train_scenes;
  }
  spdlog::info(
      "train depth: {} training views ({} scenes), {} validation views ({} scenes) at "
      "{}x{}, read in {:.1f} s",
      data.train.size(), data.train_scenes, data.val.size(), data.val_scenes, 2 * o.height,
      o.height, std::chrono::duration<double>(std::chrono::steady_clock::now() - t_load).count());

  torch::manual_seed(o.seed);
  nn::DepthNetConfig config;
  config.height = o.height;
  config.stem_width = o.stem_width;
  config.widths = o.widths;
  config.branches = nn::ParseDepthBranches(o.branches);
  config.boundary = o.boundary;
  nn::DepthNet net(config);
  const fs::path ckpt = o.work_dir / "checkpoint.pt", ckpt_optim = o.work_dir / "optimizer.pt",
                 state_file = o.work_dir / "state.txt", curve = o.work_dir / "val.csv";
  int64_t start_step = 0;
  double elapsed_before = 0.0, best_delta1 = -1.0;
  int best_step = 0;
  if (o.resume) {
    std::ifstream state(state_file);
    if (!state || !fs::exists(ckpt) || !fs::exists(ckpt_optim)) {
      throw Error(o.work_dir.string() + ": no checkpoint to resume from (run without --resume)");
    }
    state >> start_step >> elapsed_before >> best_delta1 >> best_step;
    net = nn::LoadDepthNet(ckpt);
  } else if (!o.init.empty()) {
    const nn::DepthNet init = nn::LoadDepthNet(o.init);
    const nn::DepthNetConfig& c = init->config();
    if (c.branches != config.branches || c.stem_width != config.stem_width ||
        c.widths != config.widths) {
      throw Error(o.init.string() +
                  ": --init weights have another --branches, --stem-width or --widths");
    }
    // Another --height (the network is fully convolutional) or an added boundary head keep
    // every weight they can.
    const int copied = nn::CopyMatchingWeights(init, net);
    spdlog::info("train depth: initialised from {} ({} of {} tensors copied whole; trained at {})",
                 o.init.string(), copied,
                 net->named_parameters().size() + net->named_buffers().size(), c.height);
  }
  net->to(device);
  net->train();
  torch::optim::Adam adam(net->parameters(), torch::optim::AdamOptions(o.lr));
  if (o.resume) {
    torch::load(adam, ckpt_optim.string());
    TrimCurveAfterStep(curve, start_step);
    spdlog::info("train depth: resumed from step {}", start_step);
  } else {
    std::ofstream out(curve, std::ios::trunc);
    out << "step,elapsed_s,train_loss,abs_rel,rmse,rmse_log,delta1,delta2,delta3,label_accuracy,"
           "boundary_precision,boundary_recall\n";
  }
  report.parameters = nn::CountParameters(*net);
  spdlog::info("train depth: {} network, {} parameters, batch {}, {} steps, lr {}, on {}",
               o.branches, report.parameters, o.batch, o.steps, o.lr, report.device);

  const auto t0 = std::chrono::steady_clock::now();
  auto elapsed = [&] {
    return elapsed_before +
           std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  };
  double loss_sum = 0.0;
  int loss_n = 0;
  auto validate_and_checkpoint = [&](int64_t step) {
    const DepthValidation v = Validate(net, data.val, o.height, o.max_val_views, device);
    {
      std::ofstream out(curve, std::ios::app);
      out << step << "," << elapsed() << "," << (loss_n > 0 ? loss_sum / loss_n : 0.0) << ","
          << v.abs_rel << "," << v.rmse << "," << v.rmse_log << "," << v.delta1 << "," << v.delta2
          << "," << v.delta3 << "," << v.label_accuracy << "," << v.boundary_precision << ","
          << v.boundary_recall << "\n";
    }
    spdlog::info(
        "train depth step {}: validation AbsRel {:.3f}, RMSE {:.3f} m, delta1 {:.3f}, "
        "labels {:.3f}, boundary precision {:.3f} recall {:.3f}",
        step, v.abs_rel, v.rmse, v.delta1, v.label_accuracy, v.boundary_precision,
        v.boundary_recall);
    net->to(torch::kCPU);
    if (v.delta1 > best_delta1) {
      best_delta1 = v.delta1;
      best_step = static_cast<int>(step);
      report.best = v;
      nn::SaveDepthNet(net, o.output);
    }
    nn::SaveDepthNet(net, ckpt);
    net->to(device);
    torch::save(adam, ckpt_optim.string());
    std::ofstream state(state_file, std::ios::trunc);
    state << step << " " << elapsed() << " " << best_delta1 << " " << best_step << "\n";
    loss_sum = 0.0;
    loss_n = 0;
  };

  std::vector<size_t> order(data.train.size());
  for (int64_t step = start_step; step < o.steps; ++step) {
    if (step == start_step && !o.resume) validate_and_checkpoint(0);
    // Batches depend only on (seed, step): a resumed run sees the same data.
    std::mt19937_64 rng(o.seed * 1000003ULL + static_cast<uint64_t>(step));
    std::vector<DepthSample> augmented;
    std::vector<const DepthSample*> group;
    augmented.reserve(static_cast<size_t>(o.batch));
    for (int k = 0; k < o.batch; ++k) {
      augmented.push_back(data.train[rng() % data.train.size()]);
      AugmentDepthSample(augmented.back(), o.height, rng(), o.augment);
    }
    for (const DepthSample& s : augmented) group.push_back(&s);
    const Batch b = MakeBatch(group, o.height, device, net->config().boundary);
    for (auto& group_options : adam.param_groups()) {
      static_cast<torch::optim::AdamOptions&>(group_options.options())
          .lr(DepthLearningRate(o, step));
    }
    adam.zero_grad();
    const torch::Tensor loss = TotalLoss(net->forward(b.rgb), b, o);
    loss.backward();
    adam.step();
    loss_sum += loss.item<double>();
    ++loss_n;
    ++report.steps_run;
    if ((step + 1) % 50 == 0) {
      spdlog::info("train depth step {}/{}: loss {:.4f}, lr {:.2e}, {:.2f} s/step", step + 1,
                   o.steps, loss_sum / loss_n, DepthLearningRate(o, step),
                   (elapsed() - elapsed_before) / report.steps_run);
    }
    if ((step + 1) % o.val_every == 0 || step + 1 == o.steps) validate_and_checkpoint(step + 1);
  }
  report.seconds = elapsed() - elapsed_before;
  report.best_step = best_step;
  spdlog::info("train depth: best validation delta1 {:.3f} at step {}, wrote {}", best_delta1,
               best_step, o.output.string());
  return report;
}

}  // namespace eyelevel
