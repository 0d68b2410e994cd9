#include "eyelevel/nn/inpaint_crops.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <random>
#include <sstream>

#include <opencv2/imgproc.hpp>
#include <opencv2/photo.hpp>

#include "eyelevel/geometry/perspective.h"
#include "eyelevel/geometry/sphere.h"
#include "eyelevel/image/depth_edges.h"
#include "eyelevel/image/io.h"
#include "eyelevel/image/resample.h"
#include "eyelevel/nn/inpaint_net.h"
#include "eyelevel/synth/dataset.h"
#include "eyelevel/util/error.h"
#include "eyelevel/util/fs.h"
#include "eyelevel/util/log.h"
#include "eyelevel/util/progress.h"
#include "eyelevel/util/threads.h"

namespace eyelevel {
namespace {

constexpr char kCacheMagic[8] = {'E', 'L', 'C', 'R', 'O', 'P', 'S', '1'};

// A shifted view loaded from disk.
struct ViewData {
  ImageF rgb;
  DepthMap depth;
  LabelMap labels;
  ImageU8 disocclusion;
};

// A deterministic generator for one (scene, view, crop) triple.
std::mt19937_64 CropRng(uint64_t seed, uint64_t scene, uint64_t view, uint64_t crop) {
  std::seed_seq seq{static_cast<uint32_t>(seed), static_cast<uint32_t>(seed >> 32),
                    static_cast<uint32_t>(scene), static_cast<uint32_t>(view),
                    static_cast<uint32_t>(crop)};
  return std::mt19937_64(seq);
}

double Uniform(std::mt19937_64& rng, double lo, double hi) {
  return std::uniform_real_distribution<double>(lo, hi)(rng);
}

cv::Mat Wrap(std::vector<uint8_t>& v, int size) { return cv::Mat(size, size, CV_8U, v.data()); }

float MedianOf(std::vector<float>& values) {
  if (values.empty()) return std::numeric_limits<float>::infinity();
  const auto mid = values.begin() + static_cast<std::ptrdiff_t>(values.size() / 2);
  std::nth_element(values.begin(), mid, values.end());
  return *mid;
}

// Cuts one crop centred near a disoccluded pixel; nullopt when the crop is unusable.
std::optional<InpaintCrop> CutCrop(const ViewData& view, const std::vector<int>& disoccluded,
                                   const InpaintCropOptions& o, std::mt19937_64& rng) {
  const int s = o.size;
  const int pw = view.rgb.width(), ph = view.rgb.height();
  const int64_t n = static_cast<int64_t>(s) * s;
  // Place the camera on a disoccluded pixel, jittered.
  const int pick =
      disoccluded[std::uniform_int_distribution<size_t>(0, disoccluded.size() - 1)(rng)];
  const LonLat ll = EquirectPixelToLonLat(pick % pw, pick / pw, pw, ph);
  PerspectiveCamera cam;
  cam.hfov_deg = Uniform(rng, o.min_hfov_deg, o.max_hfov_deg);
  cam.yaw_deg = RadToDeg(ll.lon) + Uniform(rng, -0.25, 0.25) * cam.hfov_deg;
  cam.pitch_deg =
      std::clamp(RadToDeg(ll.lat) + Uniform(rng, -0.2, 0.2) * cam.hfov_deg, -75.0, 75.0);
  cam.width = s;
  cam.height = s;

  InpaintCrop crop;
  crop.rgb.resize(static_cast<size_t>(n) * 3);
  crop.depth_m.resize(static_cast<size_t>(n));
  crop.labels.resize(static_cast<size_t>(n));
  std::vector<uint8_t> raw(static_cast<size_t>(n));
  for (int y = 0; y < s; ++y) {
    for (int x = 0; x < s; ++x) {
      const int64_t i = static_cast<int64_t>(y) * s + x;
      const PixelCoord p = DirectionToEquirectPixel(cam.PixelToDirection(x, y), pw, ph);
      float rgb[3];
      SampleEquirectBilinear(view.rgb, p.x, p.y, rgb);
      for (int c = 0; c < 3; ++c) {
        crop.rgb[3 * i + c] =
            static_cast<uint8_t>(std::lround(std::clamp(rgb[c], 0.0f, 1.0f) * 255.0f));
      }
      const int xi = WrapColumn(static_cast<int>(std::lround(p.x)), pw);
      const int yi = std::clamp(static_cast<int>(std::lround(p.y)), 0, ph - 1);
      crop.depth_m[i] = view.depth.at(xi, yi);
      crop.labels[i] = view.labels.at(xi, yi);
      raw[i] = view.disocclusion.at(xi, yi) != 0 ? 1 : 0;
    }
  }

  // Hole = dilated disocclusion, per connected component, minus the nearer foreground; the
  // band around each component marks that foreground as unknown (neither context nor hole).
  const int dilate_px = std::uniform_int_distribution<int>(0, o.max_dilate_px)(rng);
  std::vector<uint8_t> dilated = raw;
  if (dilate_px > 0) {
    const cv::Mat k = cv::getStructuringElement(cv::MORPH_ELLIPSE,
                                                cv::Size(2 * dilate_px + 1, 2 * dilate_px + 1));
    cv::dilate(Wrap(raw, s), Wrap(dilated, s), k);
  }
  cv::Mat comp_labels;
  const int num_comp = cv::connectedComponents(Wrap(dilated, s), comp_labels, 8, CV_32S);
  crop.hole.assign(static_cast<size_t>(n), 0);
  std::vector<uint8_t> unknown(static_cast<size_t>(n), 0);
  std::vector<float> all_hole_depths;
  const cv::Mat band_kernel =
      cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * o.band_px + 1, 2 * o.band_px + 1));
  for (int c = 1; c < num_comp; ++c) {
    std::vector<float> depths;
    std::vector<uint8_t> member(static_cast<size_t>(n), 0);
    for (int64_t i = 0; i < n; ++i) {
      if (comp_labels.at<int>(static_cast<int>(i)) != c) continue;
      member[i] = 1;
      if (raw[i] != 0 && !std::isnan(crop.depth_m[i])) depths.push_back(crop.depth_m[i]);
    }
    if (depths.empty()) continue;
    const float median = MedianOf(depths);
    const float near_limit = static_cast<float>(o.foreground_ratio) * median;
    std::vector<uint8_t> band(static_cast<size_t>(n), 0);
    cv::dilate(Wrap(member, s), Wrap(band, s), band_kernel);
    for (int64_t i = 0; i < n; ++i) {
      const float d = crop.depth_m[i];
      const bool nearer = !(d >= near_limit);  // NaN counts as nearer (unknown).
      if (member[i] != 0 && (raw[i] != 0 || !nearer)) {
        crop.hole[i] = 1;
        if (!std::isnan(d)) all_hole_depths.push_back(d);
      } else if (band[i] != 0 && nearer) {
        unknown[i] = 1;
      }
    }
  }
  // Random strokes over the background (depth near or beyond the hole's), starting in the hole.
  if (!all_hole_depths.empty() && Uniform(rng, 0.0, 1.0) < o.stroke_probability) {
    std::vector<int64_t> hole_pixels;
    for (int64_t i = 0; i < n; ++i) {
      if (crop.hole[i] != 0) hole_pixels.push_back(i);
    }
    const float near_limit = static_cast<float>(o.foreground_ratio) * MedianOf(all_hole_depths);
    std::vector<uint8_t> strokes(static_cast<size_t>(n), 0);
    cv::Mat stroke_mat = Wrap(strokes, s);
    const int count = std::uniform_int_distribution<int>(1, 2)(rng);
    for (int k = 0; k < count; ++k) {
      const int64_t start =
          hole_pixels[std::uniform_int_distribution<size_t>(0, hole_pixels.size() - 1)(rng)];
      cv::Point p(static_cast<int>(start % s), static_cast<int>(start / s));
      const int thickness = std::uniform_int_distribution<int>(3, std::max(4, s / 14))(rng);
      const int segments = std::uniform_int_distribution<int>(1, 4)(rng);
      double angle = Uniform(rng, 0.0, kTwoPi);
      for (int j = 0; j < segments; ++j) {
        angle += Uniform(rng, -1.2, 1.2);
        const double len = Uniform(rng, 0.05, 0.2) * s;
        const cv::Point q(std::clamp(static_cast<int>(p.x + len * std::cos(angle)), 0, s - 1),
                          std::clamp(static_cast<int>(p.y + len * std::sin(angle)), 0, s - 1));
        cv::line(stroke_mat, p, q, cv::Scalar(1), thickness, cv::LINE_8);
        p = q;
      }
    }
    for (int64_t i = 0; i < n; ++i) {
      if (strokes[i] != 0 && unknown[i] == 0 && crop.depth_m[i] >= near_limit) crop.hole[i] = 1;
    }
  }

  // Context: everything else with a valid (finite or sky) depth.
  crop.context.assign(static_cast<size_t>(n), 0);
  int64_t holes = 0, known = 0;
  for (int64_t i = 0; i < n; ++i) {
    holes += crop.hole[i];
    if (crop.hole[i] == 0 && unknown[i] == 0 && !std::isnan(crop.depth_m[i]) &&
        crop.depth_m[i] > 0.0f) {
      crop.context[i] = 1;
      ++known;
    }
  }
  if (holes < 16 || holes > n * 6 / 10 || known < n / 4) return std::nullopt;
  DepthMap depth(s, s, 1);
  std::memcpy(depth.data(), crop.depth_m.data(), sizeof(float) * static_cast<size_t>(n));
  ImageU8 context(s, s, 1);
  std::memcpy(context.data(), crop.context.data(), static_cast<size_t>(n));
  const ImageU8 edges = ContextDepthEdges(depth, context);
  crop.edges.assign(edges.data(), edges.data() + n);
  return crop;
}

template <typename T>
void WriteVector(std::ostream& out, const std::vector<T>& v) {
  out.write(reinterpret_cast<const char*>(v.data()),
            static_cast<std::streamsize>(v.size() * sizeof(T)));
}

template <typename T>
void ReadVector(std::istream& in, std::vector<T>& v, size_t count) {
  v.resize(count);
  in.read(reinterpret_cast<char*>(v.data()), static_cast<std::streamsize>(count * sizeof(T)));
}

}  // namespace

void InpaintCropOptions::Check() const {
  if (size < 32 || size > 512 || size % 32 != 0) {
    throw Error("crop size must be a multiple of 32 in [32, 512] (got " + std::to_string(size) +
                ")");
  }
  if (crops_per_view < 1) throw Error("crops per view must be >= 1");
  if (!(min_hfov_deg > 10.0 && max_hfov_deg < 120.0 && min_hfov_deg <= max_hfov_deg)) {
    throw Error("crop field of view range must lie in (10, 120) degrees");
  }
  if (val_scenes < 1) throw Error("at least one validation scene is needed");
  if (max_scenes < 0 || max_dilate_px < 0 || band_px < 1) throw Error("bad crop options");
  if (!(foreground_ratio > 0.0 && foreground_ratio < 1.0)) {
    throw Error("foreground ratio must be in (0, 1)");
  }
}

std::string InpaintCropOptions::Key() const {
  std::ostringstream out;
  out << "size=" << size << " per_view=" << crops_per_view << " hfov=" << min_hfov_deg << ","
      << max_hfov_deg << " val=" << val_scenes << " max_scenes=" << max_scenes
      << " dilate=" << max_dilate_px << " band=" << band_px << " fg=" << foreground_ratio
      << " strokes=" << stroke_probability << " seed=" << seed;
  return out.str();
}

InpaintCropSet BuildInpaintCrops(const std::filesystem::path& data_dir,
                                 const InpaintCropOptions& options) {
  options.Check();
  if (!std::filesystem::is_directory(data_dir)) {
    throw Error(data_dir.string() +
                ": training data folder does not exist (make one with "
                "`eyelevel synth`)");
  }
  std::vector<SynthSceneInfo> scenes = ListSynthScenes(data_dir);
  if (options.max_scenes > 0 && static_cast<int>(scenes.size()) > options.max_scenes) {
    scenes.resize(static_cast<size_t>(options.max_scenes));
  }
  struct Job {
    int scene;
    int view;
    std::filesystem::path folder;
    bool val;
  };
  std::vector<Job> jobs;
  const int num_scenes = static_cast<int>(scenes.size());
  if (num_scenes < options.val_scenes + 1) {
    throw Error(data_dir.string() + ": " + std::to_string(num_scenes) +
                " scenes found, need at least " + std::to_string(options.val_scenes + 1) + " (" +
                std::to_string(options.val_scenes) + " are held out for validation)");
  }
  for (int si = 0; si < num_scenes; ++si) {
    const bool val = si >= num_scenes - options.val_scenes;
    for (size_t vi = 0; vi < scenes[si].views.size(); ++vi) {
      const SynthViewInfo& v = scenes[si].views[vi];
      const std::filesystem::path folder = scenes[si].folder / v.name;
      if (std::abs(v.shift_m) < 1e-6 || !std::filesystem::exists(folder / "disocclusion.png")) {
        continue;
      }
      jobs.push_back({si, static_cast<int>(vi), folder, val});
    }
  }
  if (jobs.empty()) {
    throw Error(data_dir.string() +
                ": no shifted views with disocclusion.png found (expected the layout written by "
                "`eyelevel synth`)");
  }
  std::vector<std::vector<InpaintCrop>> per_job(jobs.size());
  Progress progress("cutting inpainting crops", static_cast<int64_t>(jobs.size()));
  ParallelFor(0, static_cast<int64_t>(jobs.size()), [&](int64_t j) {
    const Job& job = jobs[static_cast<size_t>(j)];
    ViewData view;
    view.rgb = ConvertEncoding(ReadColor(job.folder / "rgb.png"), ColorEncoding::kSrgb).rgb;
    view.depth = ReadDepth(job.folder / "depth.exr");
    view.labels = ReadLabels(job.folder / "labels.png");
    view.disocclusion = ReadMask(job.folder / "disocclusion.png");
    if (!view.depth.SameShape(ImageF(view.rgb.width(), view.rgb.height(), 1)) ||
        view.disocclusion.width() != view.rgb.width() || view.labels.width() != view.rgb.width()) {
      throw Error(job.folder.string() + ": rgb, depth, labels and disocclusion differ in size");
    }
    std::vector<int> disoccluded, central;
    const int pw = view.rgb.width(), ph = view.rgb.height();
    for (int y = 0; y < ph; ++y) {
      for (int x = 0; x < pw; ++x) {
        if (view.disocclusion.at(x, y) == 0) continue;
        disoccluded.push_back(y * pw + x);
        if (std::abs(EquirectPixelToLonLat(x, y, pw, ph).lat) < DegToRad(65.0)) {
          central.push_back(y * pw + x);
        }
      }
    }
    const std::vector<int>& pool = central.empty() ? disoccluded : central;
    if (pool.empty()) {
      progress.Advance();
      return;
    }
    for (int c = 0; c < options.crops_per_view; ++c) {
      // A few tries per crop: some placements give a hole too small to learn from.
      for (int attempt = 0; attempt < 4; ++attempt) {
        std::mt19937_64 rng =
            CropRng(options.seed, static_cast<uint64_t>(job.scene), static_cast<uint64_t>(job.view),
                    static_cast<uint64_t>(c * 4 + attempt));
        std::optional<InpaintCrop> crop = CutCrop(view, pool, options, rng);
        if (crop) {
          per_job[static_cast<size_t>(j)].push_back(std::move(*crop));
          break;
        }
      }
    }
    progress.Advance();
  });
  InpaintCropSet set;
  set.size = options.size;
  set.views = static_cast<int>(jobs.size());
  set.val_scenes = options.val_scenes;
  set.train_scenes = num_scenes - options.val_scenes;
  for (size_t j = 0; j < jobs.size(); ++j) {
    auto& dst = jobs[j].val ? set.val : set.train;
    for (InpaintCrop& c : per_job[j]) dst.push_back(std::move(c));
  }
  if (set.train.empty() || set.val.empty()) {
    throw Error(data_dir.string() + ": no usable disocclusion crops found");
  }
  return set;
}

void SaveInpaintCrops(const std::filesystem::path& path, const InpaintCropSet& crops,
                      const InpaintCropOptions& options) {
  WriteAtomically(path, [&](const std::filesystem::path& tmp) {
    std::ofstream out(tmp, std::ios::binary);
    if (!out) throw Error(tmp.string() + ": cannot write the crop cache");
    out.write(kCacheMagic, sizeof(kCacheMagic));
    const std::string key = options.Key();
    const uint64_t header[] = {key.size(),
                               static_cast<uint64_t>(crops.size),
                               crops.train.size(),
                               crops.val.size(),
                               static_cast<uint64_t>(crops.train_scenes),
                               static_cast<uint64_t>(crops.val_scenes),
                               static_cast<uint64_t>(crops.views)};
    out.write(reinterpret_cast<const char*>(header), sizeof(header));
    out.write(key.data(), static_cast<std::streamsize>(key.size()));
    for (const auto* list : {&crops.train, &crops.val}) {
      for (const InpaintCrop& c : *list) {
        WriteVector(out, c.rgb);
        WriteVector(out, c.depth_m);
        WriteVector(out, c.context);
        WriteVector(out, c.hole);
        WriteVector(out, c.edges);
        WriteVector(out, c.labels);
      }
    }
    if (!out) throw Error(tmp.string() + ": write failed (disk full?)");
  });
}

std::optional<InpaintCropSet> LoadInpaintCrops(const std::filesystem::path& path,
                                               const InpaintCropOptions& options) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return std::nullopt;
  char magic[8];
  uint64_t header[7];
  in.read(magic, sizeof(magic));
  in.read(reinterpret_cast<char*>(header), sizeof(header));
  if (!in || std::memcmp(magic, kCacheMagic, sizeof(magic)) != 0 || header[0] > 4096) {
    return std::nullopt;
  }
  std::string key(header[0], '\0');
  in.read(key.data(), static_cast<std::streamsize>(key.size()));
  if (!in || key != options.Key()) return std::nullopt;
  InpaintCropSet set;
  set.size = static_cast<int>(header[1]);
  set.train_scenes = static_cast<int>(header[4]);
  set.val_scenes = static_cast<int>(header[5]);
  set.views = static_cast<int>(header[6]);
  const size_t n = static_cast<size_t>(set.size) * set.size;
  set.train.resize(header[2]);
  set.val.resize(header[3]);
  for (auto* list : {&set.train, &set.val}) {
    for (InpaintCrop& c : *list) {
      ReadVector(in, c.rgb, 3 * n);
      ReadVector(in, c.depth_m, n);
      ReadVector(in, c.context, n);
      ReadVector(in, c.hole, n);
      ReadVector(in, c.edges, n);
      ReadVector(in, c.labels, n);
    }
  }
  if (!in) throw Error(path.string() + ": truncated crop cache (delete it to rebuild)");
  return set;
}

InpaintCropSet LoadOrBuildInpaintCrops(const std::filesystem::path& data_dir,
                                       const std::filesystem::path& cache,
                                       const InpaintCropOptions& options) {
  options.Check();
  if (std::optional<InpaintCropSet> cached = LoadInpaintCrops(cache, options)) {
    spdlog::info("read {} training + {} validation crops from {}", cached->train.size(),
                 cached->val.size(), cache.string());
    return std::move(*cached);
  }
  InpaintCropSet set = BuildInpaintCrops(data_dir, options);
  spdlog::info("cut {} training crops ({} scenes) + {} validation crops ({} scenes) from {} views",
               set.train.size(), set.train_scenes, set.val.size(), set.val_scenes, set.views);
  SaveInpaintCrops(cache, set, options);
  spdlog::info("wrote the crop cache {}", cache.string());
  return set;
}

void HoleMetricsAccumulator::AddDepth(const InpaintCrop& crop, const float* predicted_depth_m) {
  const int64_t n = static_cast<int64_t>(crop.hole.size());
  const double median = ContextMedianDepth(crop.depth_m.data(), crop.context.data(), n);
  for (int64_t i = 0; i < n; ++i) {
    if (crop.hole[i] == 0) continue;
    const float gt = crop.depth_m[i];
    disp_sum_ +=
        std::abs(EncodeDisparity(predicted_depth_m[i], median) - EncodeDisparity(gt, median));
    ++depth_n_;
    if (std::isfinite(gt) && gt > 0.0f) {
      rel_sum_ += std::min(1.0, std::abs(static_cast<double>(predicted_depth_m[i]) - gt) / gt);
      ++rel_n_;
    }
  }
}

void HoleMetricsAccumulator::AddColor(const InpaintCrop& crop, const float* predicted_rgb) {
  const int64_t n = static_cast<int64_t>(crop.hole.size());
  for (int64_t i = 0; i < n; ++i) {
    if (crop.hole[i] == 0) continue;
    for (int c = 0; c < 3; ++c) {
      const double e = predicted_rgb[3 * i + c] - crop.rgb[3 * i + c] / 255.0;
      l1_sum_ += std::abs(e);
      sq_sum_ += e * e;
    }
    ++color_n_;
  }
}

HoleMetrics HoleMetricsAccumulator::Finish() const {
  HoleMetrics m;
  m.hole_pixels = std::max(depth_n_, color_n_);
  if (depth_n_ > 0) m.depth_disp_l1 = disp_sum_ / static_cast<double>(depth_n_);
  if (rel_n_ > 0) m.depth_abs_rel = rel_sum_ / static_cast<double>(rel_n_);
  if (color_n_ > 0) {
    m.color_l1 = l1_sum_ / (3.0 * static_cast<double>(color_n_));
    const double mse = sq_sum_ / (3.0 * static_cast<double>(color_n_));
    m.color_psnr_db = 10.0 * std::log10(1.0 / std::max(mse, 1e-12));
  }
  return m;
}

HoleMetrics EvaluateTeleaBaseline(const std::vector<InpaintCrop>& crops, int size) {
  HoleMetricsAccumulator acc;
  const int64_t n = static_cast<int64_t>(size) * size;
  for (const InpaintCrop& crop : crops) {
    cv::Mat mask(size, size, CV_8U);
    for (int64_t i = 0; i < n; ++i) mask.data[i] = crop.context[i] != 0 ? 0 : 255;
    // Depth, as normalised disparity (scale-free, sky = 0), then back to metres.
    const double median = ContextMedianDepth(crop.depth_m.data(), crop.context.data(), n);
    // OpenCV 4.6's Telea gives wrong values on CV_32F images (masked values leak in); its
    // 16-bit path is exact, so disparity goes in as fixed point.
    constexpr double kScale = 4000.0;  // kMaxDisparity * kScale < 65536.
    cv::Mat disp(size, size, CV_16U);
    for (int64_t i = 0; i < n; ++i) {
      disp.ptr<uint16_t>()[i] = static_cast<uint16_t>(std::lround(
          crop.context[i] != 0 ? EncodeDisparity(crop.depth_m[i], median) * kScale : 0.0));
    }
    cv::Mat disp_filled;
    cv::inpaint(disp, mask, disp_filled, 5.0, cv::INPAINT_TELEA);
    std::vector<float> depth(static_cast<size_t>(n));
    for (int64_t i = 0; i < n; ++i) {
      depth[i] =
          DecodeDisparity(static_cast<float>(disp_filled.ptr<uint16_t>()[i] / kScale), median);
    }
    acc.AddDepth(crop, depth.data());
    // Colour, 8-bit sRGB.
    cv::Mat rgb(size, size, CV_8UC3);
    for (int64_t i = 0; i < 3 * n; ++i) {
      rgb.data[i] = crop.context[i / 3] != 0 ? crop.rgb[i] : 0;
    }
    cv::Mat rgb_filled;
    cv::inpaint(rgb, mask, rgb_filled, 5.0, cv::INPAINT_TELEA);
    std::vector<float> color(static_cast<size_t>(3 * n));
    for (int64_t i = 0; i < 3 * n; ++i) color[i] = rgb_filled.data[i] / 255.0f;
    acc.AddColor(crop, color.data());
  }
  return acc.Finish();
}

}  // namespace eyelevel
