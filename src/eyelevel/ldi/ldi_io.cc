#include "eyelevel/ldi/ldi_io.h"

#include <unistd.h>

#include <cmath>
#include <fstream>
#include <limits>
#include <string>
#include <system_error>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "eyelevel/util/error.h"

namespace eyelevel {
namespace fs = std::filesystem;
namespace {

constexpr const char* kFormatName = "eyelevel-ldi";
constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

std::string LayerFile(int layer, const char* what, const char* ext) {
  return "layer" + std::to_string(layer) + "_" + what + ext;
}

void Write(const fs::path& path, const cv::Mat& mat) {
  std::vector<int> params;
  if (path.extension() == ".exr") params = {cv::IMWRITE_EXR_TYPE, cv::IMWRITE_EXR_TYPE_FLOAT};
  bool ok = false;
  try {
    ok = cv::imwrite(path.string(), mat, params);
  } catch (const cv::Exception& e) {
    throw Error("cannot write " + path.string() + ": " + e.what());
  }
  if (!ok) throw Error("cannot write " + path.string());
}

cv::Mat Read(const fs::path& path, int type, int width, int height) {
  if (!fs::is_regular_file(path)) throw Error("LDI file missing: " + path.string());
  cv::Mat mat;
  try {
    mat = cv::imread(path.string(), cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception& e) {
    throw Error("cannot read " + path.string() + ": " + e.what());
  }
  if (mat.empty()) throw Error("cannot read " + path.string());
  if (mat.type() != type || mat.cols != width || mat.rows != height) {
    throw Error(path.string() + ": expected a " + std::to_string(width) + "x" +
                std::to_string(height) + " image of the LDI's layout");
  }
  return mat;
}

// Channel of the links image that holds direction d, so the PNG's RGBA reads right, left, up,
// down (OpenCV orders BGRA).
constexpr int kLinkChannel[kNumLinkDirs] = {2, 1, 0, 3};

}  // namespace

void SaveLdi(const fs::path& path, const Ldi& ldi, const LdiMetadata& metadata) {
  const int w = ldi.width(), h = ldi.height(), layers = ldi.num_layers();
  if (path.empty()) throw Error("LDI output path is empty");
  if (fs::exists(path) && !fs::is_regular_file(path / "manifest.json")) {
    throw Error("refusing to replace " + path.string() + ": it exists and is not an LDI folder");
  }
  const fs::path parent = path.parent_path().empty() ? fs::path(".") : path.parent_path();
  if (!fs::is_directory(parent)) throw Error("output folder does not exist: " + parent.string());
  const fs::path tmp = parent / (path.filename().string() + ".tmp-" + std::to_string(getpid()));
  std::error_code ec;
  fs::remove_all(tmp, ec);
  if (!fs::create_directory(tmp, ec)) {
    throw Error("cannot create " + tmp.string() + ": " + ec.message());
  }
  try {
    // Pixel -> sample of each layer.
    std::vector<cv::Mat> color(layers), depth(layers), labels(layers), links(layers), matte(layers);
    for (int k = 0; k < layers; ++k) {
      color[k] = cv::Mat(h, w, CV_32FC3, cv::Scalar(0, 0, 0));
      depth[k] = cv::Mat(h, w, CV_32FC1, cv::Scalar(kNaN));
      labels[k] = cv::Mat(h, w, CV_8UC1, cv::Scalar(0));
      links[k] = cv::Mat(h, w, CV_8UC4, cv::Scalar(0, 0, 0, 0));
      matte[k] = cv::Mat(h, w, CV_8UC3, cv::Scalar(0, kNoMatte, kNoMatte));
    }
    for (const LdiSample& s : ldi.samples()) {
      const int k = s.layer;
      color[k].at<cv::Vec3f>(s.y, s.x) = cv::Vec3f(s.rgb[2], s.rgb[1], s.rgb[0]);
      depth[k].at<float>(s.y, s.x) = s.depth_m;
      labels[k].at<uint8_t>(s.y, s.x) = s.label;
      matte[k].at<cv::Vec3b>(s.y, s.x) = cv::Vec3b(0, s.matte[1], s.matte[0]);
      cv::Vec4b& l = links[k].at<cv::Vec4b>(s.y, s.x);
      for (int d = 0; d < kNumLinkDirs; ++d) {
        if (s.link[d] != kNoSample) {
          l[kLinkChannel[d]] = static_cast<uint8_t>(ldi.sample(s.link[d]).layer + 1);
        }
      }
    }
    nlohmann::json manifest;
    manifest["format"] = kFormatName;
    manifest["version"] = kLdiFormatVersion;
    manifest["width"] = w;
    manifest["height"] = h;
    manifest["encoding"] = ldi.encoding() == ColorEncoding::kSrgb ? "srgb" : "linear";
    manifest["depth_units"] = "metres, radial";
    manifest["num_samples"] = ldi.num_samples();
    manifest["source"] = metadata.source;
    manifest["inpainter"] = metadata.inpainter;
    manifest["max_shift_m"] = metadata.max_shift_m;
    if (metadata.capture_height_m) manifest["capture_height_m"] = *metadata.capture_height_m;
    manifest["layers"] = nlohmann::json::array();
    for (int k = 0; k < layers; ++k) {
      nlohmann::json layer;
      layer["color"] = LayerFile(k, "color", ".exr");
      layer["depth"] = LayerFile(k, "depth", ".exr");
      layer["labels"] = LayerFile(k, "labels", ".png");
      layer["links"] = LayerFile(k, "links", ".png");
      layer["matte"] = LayerFile(k, "matte", ".png");
      Write(tmp / layer["color"].get<std::string>(), color[k]);
      Write(tmp / layer["depth"].get<std::string>(), depth[k]);
      Write(tmp / layer["labels"].get<std::string>(), labels[k]);
      Write(tmp / layer["links"].get<std::string>(), links[k]);
      Write(tmp / layer["matte"].get<std::string>(), matte[k]);
      manifest["layers"].push_back(layer);
    }
    std::ofstream out(tmp / "manifest.json");
    out << manifest.dump(2) << "\n";
    out.close();
    if (!out) throw Error("cannot write " + (tmp / "manifest.json").string());
    if (fs::exists(path)) fs::remove_all(path);
    fs::rename(tmp, path);
  } catch (...) {
    fs::remove_all(tmp, ec);
    throw;
  }
}

Ldi LoadLdi(const fs::path& path, LdiMetadata* metadata) {
  const fs::path manifest_path = path / "manifest.json";
  if (!fs::is_regular_file(manifest_path)) {
    throw Error(path.string() + " is not an LDI folder (no manifest.json)");
  }
  nlohmann::json manifest;
  try {
    std::ifstream in(manifest_path);
    manifest = nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    throw Error(manifest_path.string() + ": not valid JSON (" + e.what() + ")");
  }
  int w = 0, h = 0, version = 0;
  std::string encoding;
  nlohmann::json layers;
  try {
    if (manifest.at("format").get<std::string>() != kFormatName) {
      throw Error(manifest_path.string() + ": not an eyelevel LDI manifest");
    }
    version = manifest.at("version").get<int>();
    w = manifest.at("width").get<int>();
    h = manifest.at("height").get<int>();
    encoding = manifest.at("encoding").get<std::string>();
    layers = manifest.at("layers");
    if (metadata) {
      metadata->source = manifest.value("source", "");
      metadata->inpainter = manifest.value("inpainter", "");
      metadata->max_shift_m = manifest.value("max_shift_m", 0.0);
      if (manifest.contains("capture_height_m")) {
        metadata->capture_height_m = manifest["capture_height_m"].get<double>();
      }
    }
  } catch (const nlohmann::json::exception& e) {
    throw Error(manifest_path.string() + ": missing or malformed field (" + e.what() + ")");
  }
  if (version != kLdiFormatVersion) {
    throw Error(manifest_path.string() + ": LDI format version " + std::to_string(version) +
                " is not supported (this eyelevel reads version " +
                std::to_string(kLdiFormatVersion) + ")");
  }
  if (encoding != "srgb" && encoding != "linear") {
    throw Error(manifest_path.string() + ": unknown colour encoding '" + encoding + "'");
  }
  if (!layers.is_array() || layers.empty() || layers.size() > 255) {
    throw Error(manifest_path.string() + ": needs 1 to 255 layers");
  }
  Ldi ldi(w, h, encoding == "srgb" ? ColorEncoding::kSrgb : ColorEncoding::kLinear);
  const int num_layers = static_cast<int>(layers.size());
  std::vector<cv::Mat> links(num_layers);
  // Sample index of each (layer, pixel), -1 when absent.
  std::vector<std::vector<int32_t>> index(num_layers);
  for (int k = 0; k < num_layers; ++k) {
    auto file = [&](const char* key) {
      try {
        return path / layers[k].at(key).get<std::string>();
      } catch (const nlohmann::json::exception&) {
        throw Error(manifest_path.string() + ": layer " + std::to_string(k) + " has no " + key);
      }
    };
    const cv::Mat color = Read(file("color"), CV_32FC3, w, h);
    const cv::Mat depth = Read(file("depth"), CV_32FC1, w, h);
    const cv::Mat labels = Read(file("labels"), CV_8UC1, w, h);
    links[k] = Read(file("links"), CV_8UC4, w, h);
    const cv::Mat matte = Read(file("matte"), CV_8UC3, w, h);
    index[k].assign(static_cast<size_t>(w) * h, kNoSample);
    for (int y = 0; y < h; ++y) {
      for (int x = 0; x < w; ++x) {
        const float d = depth.at<float>(y, x);
        if (std::isnan(d)) {
          if (k == 0) throw Error(file("depth").string() + ": layer 0 must cover every pixel");
          continue;
        }
        LdiSample s;
        const cv::Vec3f& c = color.at<cv::Vec3f>(y, x);
        s.rgb = {c[2], c[1], c[0]};
        s.depth_m = d;
        s.x = x;
        s.y = y;
        s.label = labels.at<uint8_t>(y, x);
        const cv::Vec3b& m = matte.at<cv::Vec3b>(y, x);
        s.matte = {m[2], m[1]};
        s.layer = static_cast<uint8_t>(k);
        index[k][static_cast<size_t>(y) * w + x] = ldi.AddSample(s);
      }
    }
  }
  // Restore the links (each set from both ends; Link is idempotent).
  for (int k = 0; k < num_layers; ++k) {
    for (int y = 0; y < h; ++y) {
      for (int x = 0; x < w; ++x) {
        const int32_t a = index[k][static_cast<size_t>(y) * w + x];
        if (a == kNoSample) continue;
        const cv::Vec4b& l = links[k].at<cv::Vec4b>(y, x);
        for (int d = 0; d < kNumLinkDirs; ++d) {
          const int target_layer = l[kLinkChannel[d]] - 1;
          if (target_layer < 0) continue;
          const auto [nx, ny] = ldi.Neighbor(x, y, static_cast<LinkDir>(d));
          const int32_t b = target_layer < num_layers
                                ? index[target_layer][static_cast<size_t>(ny) * w + nx]
                                : kNoSample;
          if (b == kNoSample) {
            throw Error(path.string() + ": layer " + std::to_string(k) + " pixel (" +
                        std::to_string(x) + ", " + std::to_string(y) +
                        ") links to a missing sample");
          }
          ldi.Link(a, static_cast<LinkDir>(d), b);
        }
      }
    }
  }
  try {
    ldi.Validate();
  } catch (const Error& e) {
    throw Error(path.string() + ": corrupt LDI: " + e.what());
  }
  return ldi;
}

}  // namespace eyelevel
