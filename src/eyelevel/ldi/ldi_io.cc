#include "eyelevel/ldi/ldi_io.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <string>
#include <system_error>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "eyelevel/image/decode.h"
#include "eyelevel/util/error.h"
#include "eyelevel/util/fs.h"
#include "eyelevel/util/limits.h"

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

constexpr uintmax_t kMaxManifestBytes = 1 << 20;  // A real manifest is about 2 KB.
constexpr const char* kLayerKeys[] = {"color", "depth", "labels", "links", "matte"};

cv::Mat Read(const fs::path& path, int type, int width, int height) {
  std::error_code ec;
  const fs::file_status status = fs::status(path, ec);
  if (!fs::exists(status)) throw Error("LDI file missing: " + path.string());
  if (!fs::is_regular_file(status)) {
    throw Error(path.string() + ": LDI layer file is not a regular file");
  }
  // Decoding checks the size against the pixel limit from the header first.
  const cv::Mat mat = DecodeImageFile(path, "LDI layer file");
  if (mat.cols != width || mat.rows != height) {
    throw Error(path.string() + ": expected a " + std::to_string(width) + "x" +
                std::to_string(height) + " image of the LDI's layout, the file is " +
                std::to_string(mat.cols) + "x" + std::to_string(mat.rows));
  }
  if (mat.type() != type) {
    throw Error(path.string() + ": expected a " + std::to_string(width) + "x" +
                std::to_string(height) + " image of the LDI's layout");
  }
  return mat;
}

// Channel of the links image that holds direction d, so the PNG's RGBA reads right, left, up,
// down (OpenCV orders BGRA).
constexpr int kLinkChannel[kNumLinkDirs] = {2, 1, 0, 3};

// The layer file a manifest names under `key`: a plain file name in the LDI folder (no folder
// part, no "..", not absolute), so a manifest can never make the reader open another file.
fs::path LayerPath(const fs::path& folder, const fs::path& manifest_path,
                   const nlohmann::json& layer, int k, const char* key) {
  const std::string where = manifest_path.string() + ": layer " + std::to_string(k);
  if (!layer.is_object() || !layer.contains(key) || !layer[key].is_string()) {
    throw Error(where + " has no " + key + " file name");
  }
  const std::string name = layer[key].get<std::string>();
  if (name.empty() || name == "." || name == ".." || name.find('/') != std::string::npos ||
      name.find('\0') != std::string::npos) {
    throw Error(where + " names " + key + " file '" + name +
                "', which is not a file name inside the LDI folder");
  }
  return folder / name;
}

// Parses `folder`/manifest.json (a regular file of at most 1 MB holding a JSON object).
nlohmann::json ReadManifest(const fs::path& folder) {
  const fs::path manifest_path = folder / "manifest.json";
  std::error_code ec;
  if (!fs::is_regular_file(manifest_path, ec)) {
    throw Error(folder.string() + " is not an LDI folder (no manifest.json)");
  }
  if (fs::file_size(manifest_path, ec) > kMaxManifestBytes) {
    throw Error(manifest_path.string() + ": too large for an LDI manifest");
  }
  nlohmann::json manifest;
  try {
    std::ifstream in(manifest_path);
    manifest = nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    throw Error(manifest_path.string() + ": not valid JSON (" + e.what() + ")");
  }
  if (!manifest.is_object()) throw Error(manifest_path.string() + ": not a JSON object");
  return manifest;
}

// Returns normally when `folder` is an LDI that SaveLdi may replace: its manifest says it is
// one, and it holds nothing but the manifest and the layer files the manifest names (so nothing a
// user put there is deleted). Throws Error saying why not otherwise.
void CheckReplaceableLdi(const fs::path& folder) {
  const std::string refuse = "refusing to replace " + folder.string() + ": ";
  nlohmann::json manifest;
  try {
    manifest = ReadManifest(folder);
  } catch (const Error& e) {
    throw Error(refuse + "it is not an EyeLevel LDI (" + e.what() + ")");
  }
  if (!manifest.contains("format") || manifest["format"] != kFormatName) {
    throw Error(refuse + "its manifest.json is not an EyeLevel LDI manifest");
  }
  std::vector<std::string> known = {"manifest.json"};
  if (manifest.contains("layers") && manifest["layers"].is_array()) {
    for (const nlohmann::json& layer : manifest["layers"]) {
      if (!layer.is_object()) continue;
      for (const char* key : kLayerKeys) {
        if (layer.contains(key) && layer[key].is_string()) known.push_back(layer[key]);
      }
    }
  }
  std::error_code ec;
  for (fs::directory_iterator it(folder, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    const bool listed = std::find(known.begin(), known.end(), name) != known.end();
    if (!listed || !it->is_regular_file()) {
      throw Error(refuse + "it holds " + name + ", which is not part of the LDI");
    }
  }
  if (ec) throw Error(refuse + "cannot list it (" + ec.message() + ")");
}

}  // namespace

void CheckLdiOutput(const fs::path& path) {
  if (path.empty()) throw Error("LDI output path is empty");
  const fs::path parent = path.parent_path().empty() ? fs::path(".") : path.parent_path();
  std::error_code ec;
  if (!fs::is_directory(parent, ec)) {
    throw Error(path.string() + ": output folder " + parent.string() + " does not exist");
  }
  const fs::file_status status = fs::symlink_status(path, ec);
  if (!fs::exists(status)) return;
  if (fs::is_symlink(status) || !fs::is_directory(status)) {
    throw Error("refusing to replace " + path.string() + ": it is not a folder");
  }
  CheckReplaceableLdi(path);
}

void SaveLdi(const fs::path& path, const Ldi& ldi, const LdiMetadata& metadata) {
  const int w = ldi.width(), h = ldi.height(), layers = ldi.num_layers();
  if (path.empty()) throw Error("LDI output path is empty");
  ReplaceFolderAtomically(path, CheckReplaceableLdi, [&](StagingFolder& staging) {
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
      Write(staging.File(layer["color"]), color[k]);
      Write(staging.File(layer["depth"]), depth[k]);
      Write(staging.File(layer["labels"]), labels[k]);
      Write(staging.File(layer["links"]), links[k]);
      Write(staging.File(layer["matte"]), matte[k]);
      manifest["layers"].push_back(layer);
    }
    const fs::path manifest_path = staging.File("manifest.json");
    std::ofstream out(manifest_path);
    out << manifest.dump(2) << "\n";
    out.close();
    if (!out) throw Error("cannot write " + manifest_path.string());
  });
}

Ldi LoadLdi(const fs::path& path, LdiMetadata* metadata) {
  const fs::path manifest_path = path / "manifest.json";
  const nlohmann::json manifest = ReadManifest(path);
  const std::string where = manifest_path.string() + ": ";
  const auto field = [&](const char* key) -> const nlohmann::json& {
    if (!manifest.contains(key)) throw Error(where + "missing field \"" + key + "\"");
    return manifest[key];
  };
  // A number field that must be finite and at least `min` (above it when `strict`).
  const auto number = [&](const char* key, double min, bool strict) {
    const nlohmann::json& v = field(key);
    const double x = v.is_number() ? v.get<double>() : std::numeric_limits<double>::quiet_NaN();
    if (!std::isfinite(x) || x < min || (strict && x == min)) {
      throw Error(where + "\"" + key + "\" must be a number " +
                  (strict ? "above " : "of at least ") + std::to_string(min) + ", got " + v.dump());
    }
    return x;
  };
  const auto integer = [&](const char* key) {
    const nlohmann::json& v = field(key);
    if (!v.is_number_integer()) {
      throw Error(where + "\"" + key + "\" must be an integer, got " + v.dump());
    }
    const int64_t x = v.get<int64_t>();
    if (x < 0 || x > std::numeric_limits<int>::max()) {
      throw Error(where + "\"" + key + "\" is out of range: " + v.dump());
    }
    return static_cast<int>(x);
  };
  if (!field("format").is_string() || field("format") != kFormatName) {
    throw Error(where + "not an eyelevel LDI manifest");
  }
  const nlohmann::json& version_field = field("version");
  if (!version_field.is_number_integer() || version_field.get<int64_t>() != kLdiFormatVersion) {
    throw Error(where + "LDI format version " + version_field.dump() +
                " is not supported (this eyelevel reads version " +
                std::to_string(kLdiFormatVersion) + ")");
  }
  const int w = integer("width"), h = integer("height");
  if (w != 2 * h) {
    throw Error(where + "the LDI must be 2:1, got " + std::to_string(w) + "x" + std::to_string(h));
  }
  CheckImageSize(w, h, manifest_path.string());
  const std::string encoding = field("encoding").is_string() ? field("encoding").get<std::string>()
                                                             : field("encoding").dump();
  if (encoding != "srgb" && encoding != "linear") {
    throw Error(where + "unknown colour encoding '" + encoding + "'");
  }
  const nlohmann::json& layers = field("layers");
  if (!layers.is_array() || layers.empty() || layers.size() > 255) {
    throw Error(where + "needs 1 to 255 layers");
  }
  // Provenance: checked whether or not the caller asked for it.
  const auto text = [&](const char* key) {
    return manifest.contains(key) && manifest[key].is_string() ? manifest[key].get<std::string>()
                                                               : std::string();
  };
  LdiMetadata read;
  read.source = text("source");
  read.inpainter = text("inpainter");
  read.max_shift_m = manifest.contains("max_shift_m") ? number("max_shift_m", 0.0, false) : 0.0;
  if (manifest.contains("capture_height_m")) {
    read.capture_height_m = number("capture_height_m", 0.0, true);
  }
  if (metadata) *metadata = read;
  Ldi ldi(w, h, encoding == "srgb" ? ColorEncoding::kSrgb : ColorEncoding::kLinear);
  const int num_layers = static_cast<int>(layers.size());
  {
    std::vector<fs::path> files;
    for (int k = 0; k < num_layers; ++k) {
      for (const char* key : kLayerKeys) {
        const fs::path file = LayerPath(path, manifest_path, layers[k], k, key);
        if (std::find(files.begin(), files.end(), file) != files.end()) {
          throw Error(where + "layer " + std::to_string(k) + " names " + file.filename().string() +
                      ", which another layer file already is");
        }
        files.push_back(file);
      }
    }
  }
  std::vector<cv::Mat> links(num_layers);
  // Sample index of each (layer, pixel), -1 when absent.
  std::vector<std::vector<int32_t>> index(num_layers);
  for (int k = 0; k < num_layers; ++k) {
    auto file = [&](const char* key) { return LayerPath(path, manifest_path, layers[k], k, key); };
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
        const cv::Vec3f& c = color.at<cv::Vec3f>(y, x);
        const std::string at = " at pixel " + std::to_string(x) + "," + std::to_string(y);
        if (!(d > 0.0f)) throw Error(file("depth").string() + ": depth " + std::to_string(d) + at);
        if (!std::isfinite(c[0]) || !std::isfinite(c[1]) || !std::isfinite(c[2])) {
          throw Error(file("color").string() + ": colour is not finite" + at);
        }
        if (labels.at<uint8_t>(y, x) >= kNumSemanticClasses) {
          throw Error(file("labels").string() + ": label " +
                      std::to_string(labels.at<uint8_t>(y, x)) + " is not a DESIGN.md class" + at);
        }
        LdiSample s;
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
  if (manifest.contains("num_samples") &&
      (!manifest["num_samples"].is_number_integer() ||
       manifest["num_samples"].get<int64_t>() != static_cast<int64_t>(ldi.num_samples()))) {
    throw Error(where + "\"num_samples\" is " + manifest["num_samples"].dump() +
                " but the layers hold " + std::to_string(ldi.num_samples()));
  }
  try {
    ldi.Validate();
  } catch (const Error& e) {
    throw Error(path.string() + ": corrupt LDI: " + e.what());
  }
  return ldi;
}

}  // namespace eyelevel
