// Writes the seed corpora of the fuzz targets (fuzz/corpus/<target>/) from the shipped examples:
// 32 x 16 resizes of examples/room and examples/synth_room in every format the readers accept,
// a few files they must refuse, the fixture LDI's manifest and layer files, and small images with
// Photo Sphere XMP. Deterministic: the same inputs give the same bytes.
//   eyelevel_fuzz_make_seeds SOURCE_DIR OUTPUT_DIR     (fuzz/make_seeds.sh runs it)
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "ldi_fixture.h"
#include <exiv2/exiv2.hpp>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "eyelevel/util/error.h"
#include "eyelevel/util/temp_dir.h"

namespace {

namespace fs = std::filesystem;
using eyelevel::Error;

constexpr int kSeedWidth = 32;
constexpr int kSeedHeight = 16;

cv::Mat Load(const fs::path& path) {
  cv::Mat mat = cv::imread(path.string(), cv::IMREAD_UNCHANGED);
  if (mat.empty()) throw Error("cannot read " + path.string());
  return mat;
}

// A kSeedWidth x kSeedHeight version of `mat` (area average, or nearest for codes and depth).
cv::Mat Small(const cv::Mat& mat, bool nearest) {
  cv::Mat out;
  cv::resize(mat, out, cv::Size(kSeedWidth, kSeedHeight), 0, 0,
             nearest ? cv::INTER_NEAREST : cv::INTER_AREA);
  return out;
}

std::string ReadFile(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (bytes.empty()) throw Error("cannot read " + path.string());
  return bytes;
}

void WriteFile(const fs::path& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << bytes;
  out.close();
  if (!out) throw Error("cannot write " + path.string());
}

// Encodes `mat` in the format of `name`'s extension.
std::string Encode(const std::string& name, const cv::Mat& mat,
                   const std::vector<int>& params = {}) {
  std::vector<uint8_t> bytes;
  if (!cv::imencode(fs::path(name).extension().string(), mat, bytes, params)) {
    throw Error("cannot encode " + name);
  }
  return std::string(bytes.begin(), bytes.end());
}

class Corpus {
 public:
  Corpus(const fs::path& root, const std::string& target) : dir_(root / target) {
    fs::create_directories(dir_);
  }
  // Writes a seed: `prefix` (option bytes of the target) followed by `bytes`.
  void Add(const std::string& name, const std::string& bytes, const std::string& prefix = "") {
    WriteFile(dir_ / name, prefix + bytes);
  }
  void AddImage(const std::string& name, const cv::Mat& mat, const std::vector<int>& params = {},
                const std::string& prefix = "") {
    Add(name, Encode(name, mat, params), prefix);
  }

 private:
  fs::path dir_;
};

std::string Byte(int b) { return std::string(1, static_cast<char>(b)); }

// Colour images: every format and element type ReadColor accepts.
void ImageSeeds(const fs::path& src, const fs::path& out) {
  Corpus c(out, "image");
  const cv::Mat room = Small(Load(src / "examples/room/capture_1.40m.png"), false);
  cv::Mat room16, room_float, room_grey, room_rgba;
  room.convertTo(room16, CV_16UC3, 257.0);
  room.convertTo(room_float, CV_32FC3, 1.0 / 255.0);
  cv::cvtColor(room, room_grey, cv::COLOR_BGR2GRAY);
  cv::cvtColor(room, room_rgba, cv::COLOR_BGR2BGRA);
  c.AddImage("room.png", room);
  c.AddImage("room16.png", room16);
  c.AddImage("room_grey.png", room_grey);
  c.AddImage("room_rgba.png", room_rgba);
  c.AddImage("room.jpg", room, {cv::IMWRITE_JPEG_QUALITY, 80});
  c.AddImage("room_progressive.jpg", room,
             {cv::IMWRITE_JPEG_QUALITY, 60, cv::IMWRITE_JPEG_PROGRESSIVE, 1});
  c.AddImage("room_grey.jpg", room_grey, {cv::IMWRITE_JPEG_QUALITY, 80});
  c.AddImage("room.webp", room, {cv::IMWRITE_WEBP_QUALITY, 50});
  c.AddImage("room_lossless.webp", room, {cv::IMWRITE_WEBP_QUALITY, 101});
  c.AddImage("room8.tif", room);
  c.AddImage("room16.tif", room16);
  c.AddImage("room_float.tif", room_float);
  c.AddImage("room.exr", room_float, {cv::IMWRITE_EXR_TYPE, cv::IMWRITE_EXR_TYPE_FLOAT});
  c.AddImage("room_half.exr", room_float, {cv::IMWRITE_EXR_TYPE, cv::IMWRITE_EXR_TYPE_HALF});
  c.AddImage("room.hdr", room_float);
  c.AddImage("room.bmp", room);  // OpenCV reads it, EyeLevel must refuse it.
  c.AddImage("synth_room.png", Small(Load(src / "examples/synth_room/rgb.png"), false));
}

// Depth maps behind the option byte of depth_fuzzer.cc (bits 0-1 units, bit 2 scale set, bits
// 3-5 the scale index).
void DepthSeeds(const fs::path& src, const fs::path& out) {
  Corpus c(out, "depth");
  const cv::Mat room = Small(Load(src / "examples/room/capture_1.40m_depth.exr"), true);
  const cv::Mat synth = Small(Load(src / "examples/synth_room/depth.exr"), true);
  cv::Mat room1;  // First channel, float metres.
  cv::extractChannel(room, room1, 0);
  cv::Mat mm(room1.size(), CV_16UC1), stanford(room1.size(), CV_16UC1),
      eight(room1.size(), CV_8UC1);
  for (int y = 0; y < room1.rows; ++y) {
    for (int x = 0; x < room1.cols; ++x) {
      const float d = room1.at<float>(y, x);
      const bool valid = std::isfinite(d) && d > 0.0f && x != 5;  // Column 5: invalid codes.
      mm.at<uint16_t>(y, x) = valid ? cv::saturate_cast<uint16_t>(d * 1000.0f) : 0;
      stanford.at<uint16_t>(y, x) = valid ? cv::saturate_cast<uint16_t>(d * 512.0f) : 65535;
      eight.at<uint8_t>(y, x) = cv::saturate_cast<uint8_t>(d * 10.0f);
    }
  }
  cv::Mat rgb;
  cv::merge(std::vector<cv::Mat>{room1, room1, room1}, rgb);
  cv::Mat sky = room1.clone();
  sky.at<float>(0, 0) = std::numeric_limits<float>::infinity();
  sky.at<float>(0, 1) = std::numeric_limits<float>::quiet_NaN();
  sky.at<float>(0, 2) = -1.0f;
  sky.at<float>(0, 3) = 0.0f;
  const std::vector<int> exr = {cv::IMWRITE_EXR_TYPE, cv::IMWRITE_EXR_TYPE_FLOAT};
  c.AddImage("room_m.exr", room1, exr, Byte(0));
  c.AddImage("room_sky_m.exr", sky, exr, Byte(2));
  c.AddImage("room_rgb.exr", rgb, exr, Byte(0));
  c.AddImage("room_half.exr", room1, {cv::IMWRITE_EXR_TYPE, cv::IMWRITE_EXR_TYPE_HALF}, Byte(0));
  c.AddImage("synth_m.exr", synth, exr, Byte(0));
  c.AddImage("room_float.tif", room1, {}, Byte(0));
  c.AddImage("room_mm.png", mm, {}, Byte(0));
  c.AddImage("room_stanford.png", stanford, {}, Byte(1));
  c.AddImage("room_mm_scale.png", mm, {}, Byte(4 | (0 << 3)));
  c.AddImage("room_bad_scale.png", mm, {}, Byte(4 | (3 << 3)));
  c.AddImage("room_mm.tif", mm, {}, Byte(0));
  c.AddImage("room_8bit.png", eight, {}, Byte(0));
  c.AddImage("room_8bit_scale.png", eight, {}, Byte(4 | (2 << 3)));
}

// Label maps, masks and instance maps.
void LabelSeeds(const fs::path& src, const fs::path& out) {
  Corpus c(out, "labels");
  const cv::Mat labels = Small(Load(src / "examples/room/capture_1.40m_labels.png"), true);
  cv::Mat grey3, colour, instances, mask, mask_rgba, mask_float;
  cv::merge(std::vector<cv::Mat>{labels, labels, labels}, grey3);
  colour = grey3.clone();
  colour.at<cv::Vec3b>(3, 7) = cv::Vec3b(1, 2, 3);
  labels.convertTo(instances, CV_16UC1, 1000.0);
  mask = (labels == 1);  // 0 / 255.
  cv::cvtColor(mask, mask_rgba, cv::COLOR_GRAY2BGRA);
  mask.convertTo(mask_float, CV_32FC1, 1.0 / 255.0);
  c.AddImage("labels.png", labels);
  c.AddImage("labels_grey_rgb.png", grey3);
  c.AddImage("labels_colour.png", colour);
  c.AddImage("synth_labels.png", Small(Load(src / "examples/synth_room/labels.png"), true));
  c.AddImage("instances.png", instances);
  c.AddImage("mask.png", mask);
  c.AddImage("mask_rgba.png", mask_rgba);
  c.AddImage("mask.exr", mask_float, {cv::IMWRITE_EXR_TYPE, cv::IMWRITE_EXR_TYPE_FLOAT});
}

// The fixture LDI: its manifest (and variants) for ldi_manifest, its layer files for ldi_layer.
void LdiSeeds(const fs::path& out) {
  const eyelevel::TempDir tmp("eyelevel-fuzz-seeds-");
  const fs::path ldi = tmp / "scene.ldi";
  eyelevel::fuzz::SaveFixtureLdi(ldi);

  Corpus manifests(out, "ldi_manifest");
  const std::string text = ReadFile(ldi / "manifest.json");
  const nlohmann::json manifest = nlohmann::json::parse(text);
  manifests.Add("manifest.json", text);
  manifests.Add("compact.json", manifest.dump());
  nlohmann::json variant = manifest;
  variant["layers"].erase(1);
  manifests.Add("one_layer.json", variant.dump());
  variant = manifest;
  variant["encoding"] = "linear";
  variant.erase("capture_height_m");
  manifests.Add("linear.json", variant.dump());
  variant = manifest;
  variant["version"] = 2;
  manifests.Add("version2.json", variant.dump());
  variant = manifest;
  variant["width"] = 16;
  manifests.Add("width16.json", variant.dump());
  variant = manifest;
  variant["layers"][1]["depth"] = variant["layers"][0]["depth"];
  manifests.Add("layer1_is_layer0.json", variant.dump());

  // Selector byte = index into ldi_layer_fuzzer.cc's kLayerFiles.
  Corpus layers(out, "ldi_layer");
  int slot = 0;
  for (int k = 0; k < 2; ++k) {
    for (const char* what : {"color", "depth", "labels", "links", "matte"}) {
      const std::string name = manifest["layers"][k][what].get<std::string>();
      layers.Add(name, ReadFile(ldi / name), Byte(slot++));
    }
  }
}

// Small images with Photo Sphere XMP set by exiv2 (as the pose test does), valid and invalid.
void XmpSeeds(const fs::path& src, const fs::path& out) {
  Corpus c(out, "xmp");
  const eyelevel::TempDir tmp("eyelevel-fuzz-seeds-");
  cv::Mat room;
  cv::resize(Load(src / "examples/room/capture_1.40m.png"), room, cv::Size(16, 8), 0, 0,
             cv::INTER_AREA);
  const std::map<std::string, std::string> tilted = {
      {"Xmp.GPano.ProjectionType", "equirectangular"},
      {"Xmp.GPano.UsePanoramaViewer", "True"},
      {"Xmp.GPano.PoseHeadingDegrees", "270.5"},
      {"Xmp.GPano.PosePitchDegrees", "5.25"},
      {"Xmp.GPano.PoseRollDegrees", "-3"},
  };
  auto add = [&](const std::string& name, const std::map<std::string, std::string>& xmp) {
    const fs::path path = tmp / name;
    WriteFile(path, Encode(name, room, {cv::IMWRITE_JPEG_QUALITY, 50}));
    if (!xmp.empty()) {
      std::unique_ptr<Exiv2::Image> file(Exiv2::ImageFactory::open(path.string()).release());
      file->readMetadata();
      Exiv2::XmpData data = file->xmpData();
      for (const auto& [key, value] : xmp) data[key] = value;
      file->setXmpData(data);
      file->writeMetadata();
    }
    c.Add(name, ReadFile(path));
  };
  add("tilted.jpg", tilted);
  add("tilted.png", tilted);
  add("tilted.webp", tilted);
  add("tilted.tif", tilted);
  add("level.jpg", {{"Xmp.GPano.ProjectionType", "equirectangular"}});
  add("title.png", {{"Xmp.dc.title", "lang=x-default a room"}});
  add("plain.jpg", {});
  add("not_a_number.jpg", {{"Xmp.GPano.PosePitchDegrees", "five degrees"}});
  add("steep.png", {{"Xmp.GPano.PosePitchDegrees", "95"}});
  add("heading360.jpg", {{"Xmp.GPano.PoseHeadingDegrees", "360"}});
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: %s SOURCE_DIR OUTPUT_DIR\n", argv[0]);
    return 2;
  }
  try {
    const fs::path src = argv[1], out = argv[2];
    Exiv2::LogMsg::setLevel(Exiv2::LogMsg::mute);
    Exiv2::XmpParser::initialize();
    ImageSeeds(src, out);
    DepthSeeds(src, out);
    LabelSeeds(src, out);
    LdiSeeds(out);
    XmpSeeds(src, out);
    Exiv2::XmpParser::terminate();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "make_seeds: %s\n", e.what());
    return 1;
  }
  return 0;
}
