#include "eyelevel/export/gltf_export.h"

#include <gtest/gtest.h>
#include <tiny_gltf.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <string>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "eyelevel/export/texture.h"
#include "eyelevel/geometry/sphere.h"
#include "eyelevel/util/error.h"
#include "eyelevel/util/temp_dir.h"
#include "eyelevel/util/test_support.h"

namespace eyelevel {
namespace {

namespace fs = std::filesystem;

// A 64 x 32 LDI of a sphere of radius 3 m around the eye, with a sky cap above 60 degrees.
Ldi SphereLdi() {
  const int w = 64, h = 32;
  ImageF rgb(w, h, 3);
  DepthMap depth(w, h, 1);
  LabelMap labels(w, h, 1);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const bool sky = EquirectPixelToLonLat(x, y, w, h).lat > DegToRad(60.0);
      depth.at(x, y) = sky ? std::numeric_limits<float>::infinity() : 3.0f;
      labels.at(x, y) = sky ? 4 : 3;
      for (int c = 0; c < 3; ++c)
        rgb.at(x, y, c) = static_cast<float>((x + 7 * y + 31 * c) % 64) / 63.0f;
    }
  }
  return Ldi::FromImage(rgb, ColorEncoding::kSrgb, depth, labels);
}

// tinygltf's loader hook: decodes the embedded PNG / JPEG textures with OpenCV (stb is compiled
// out); image->image keeps OpenCV's BGR order.
bool DecodeImage(tinygltf::Image* image, const int, std::string* err, std::string*, int, int,
                 const unsigned char* bytes, int size, void*) {
  const cv::Mat encoded(1, size, CV_8UC1, const_cast<unsigned char*>(bytes));
  const cv::Mat decoded = cv::imdecode(encoded, cv::IMREAD_UNCHANGED);
  if (decoded.empty()) {
    *err = "undecodable image";
    return false;
  }
  image->width = decoded.cols;
  image->height = decoded.rows;
  image->component = decoded.channels();
  image->bits = 8;
  image->image.assign(decoded.data, decoded.data + decoded.total() * decoded.elemSize());
  return true;
}

tinygltf::Model LoadGlb(const fs::path& path) {
  tinygltf::TinyGLTF loader;
  loader.SetImageLoader(DecodeImage, nullptr);
  tinygltf::Model model;
  std::string err, warn;
  EXPECT_TRUE(loader.LoadBinaryFromFile(&model, &err, &warn, path.string())) << err;
  return model;
}

TEST(GltfExportTest, WritesAValidBinaryWithOneTexturedUnlitMeshPerLayerAndAManifest) {
  TempDir dir;
  const Ldi ldi = SphereLdi();
  LdiMetadata metadata;
  metadata.source = "pano.png";
  metadata.capture_height_m = 1.4;
  GltfExportOptions options;
  options.output = dir.path() / "room.glb";
  const GltfExportReport report = ExportLdiGltf(ldi, metadata, options);
  EXPECT_EQ(report.manifest, dir.path() / "room.json");
  ASSERT_EQ(report.triangles_per_layer.size(), 1u);
  EXPECT_GT(report.triangles, 0);

  const tinygltf::Model model = LoadGlb(report.glb);
  EXPECT_EQ(model.asset.version, "2.0");
  ASSERT_EQ(model.extensionsUsed.size(), 1u);
  EXPECT_EQ(model.extensionsUsed[0], "KHR_materials_unlit");
  ASSERT_EQ(model.nodes.size(), 1u);
  EXPECT_EQ(model.nodes[0].name, "layer_0");
  ASSERT_EQ(model.meshes.size(), 1u);
  const tinygltf::Primitive& primitive = model.meshes[0].primitives.at(0);
  EXPECT_EQ(primitive.mode, TINYGLTF_MODE_TRIANGLES);
  const tinygltf::Accessor& indices = model.accessors.at(primitive.indices);
  EXPECT_EQ(static_cast<int64_t>(indices.count), 3 * report.triangles);
  EXPECT_EQ(indices.componentType, TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT);
  const tinygltf::Accessor& positions = model.accessors.at(primitive.attributes.at("POSITION"));
  ASSERT_EQ(positions.minValues.size(), 3u);
  // Floor-origin frame: the sphere of radius 3 around the eye at 1.4 m; sky at 1000 m.
  EXPECT_NEAR(positions.minValues[1], 1.4 - 3.0, 1e-3);
  EXPECT_NEAR(positions.maxValues[1], 1.4 + 1000.0, 1e-2);
  const tinygltf::Material& material = model.materials.at(primitive.material);
  EXPECT_TRUE(material.doubleSided);
  EXPECT_EQ(material.extensions.count("KHR_materials_unlit"), 1u);
  const tinygltf::Texture& texture =
      model.textures.at(material.pbrMetallicRoughness.baseColorTexture.index);
  EXPECT_EQ(model.samplers.at(texture.sampler).wrapS, 10497);     // REPEAT across the seam.
  EXPECT_EQ(model.samplers.at(texture.sampler).wrapT, 33071);     // CLAMP_TO_EDGE at the poles.
  EXPECT_EQ(model.samplers.at(texture.sampler).magFilter, 9729);  // LINEAR.
  EXPECT_EQ(model.samplers.at(texture.sampler).minFilter, 9987);  // LINEAR_MIPMAP_LINEAR.
  const tinygltf::Image& image = model.images.at(texture.source);
  EXPECT_EQ(image.mimeType, "image/jpeg");  // The default.
  EXPECT_EQ(image.width, 64);
  EXPECT_EQ(image.height, 32);

  std::ifstream in(report.manifest);
  const nlohmann::json manifest = nlohmann::json::parse(in);
  EXPECT_EQ(manifest.at("format"), "eyelevel-scene");
  EXPECT_EQ(manifest.at("version"), 1);
  EXPECT_EQ(manifest.at("glb"), "room.glb");
  EXPECT_DOUBLE_EQ(manifest.at("capture_height_m").get<double>(), 1.4);
  EXPECT_EQ(manifest.at("units"), "m");
  EXPECT_EQ(manifest.at("triangles").get<int64_t>(), report.triangles);
  EXPECT_EQ(manifest.at("source"), "pano.png");
  EXPECT_EQ(manifest.at("texture_format"), "jpeg");
  EXPECT_EQ(manifest.at("texture_width"), 64);
  EXPECT_EQ(manifest.at("texture_height"), 32);
  EXPECT_NE(manifest.at("generator").get<std::string>().find("eyelevel"), std::string::npos);
}

TEST(GltfExportTest, ACaptureHeightIsRequiredAndAnExplicitOneWins) {
  TempDir dir;
  const Ldi ldi = SphereLdi();
  GltfExportOptions options;
  options.output = dir.path() / "scene.glb";
  EXPECT_NE(ErrorMessage([&] { ExportLdiGltf(ldi, {}, options); }).find("--capture-height-m"),
            std::string::npos);
  EXPECT_FALSE(fs::exists(options.output));
  options.capture_height_m = 1.7;
  LdiMetadata metadata;
  metadata.capture_height_m = 1.4;
  const GltfExportReport report = ExportLdiGltf(ldi, metadata, options);
  const tinygltf::Model model = LoadGlb(report.glb);
  const tinygltf::Accessor& positions =
      model.accessors.at(model.meshes[0].primitives[0].attributes.at("POSITION"));
  EXPECT_NEAR(positions.minValues[1], 1.7 - 3.0, 1e-3);
}

TEST(GltfExportTest, TexturesAreCappedInSizeAndEncodedAsAsked) {
  TempDir dir;
  const Ldi ldi = SphereLdi();  // 64 x 32.
  LdiMetadata metadata;
  metadata.capture_height_m = 1.4;
  for (const TextureFormat format : {TextureFormat::kPng, TextureFormat::kJpeg}) {
    for (const int cap : {16, 32, 4096}) {
      GltfExportOptions options;
      options.output = dir.path() / "capped.glb";
      options.mesh.texture.max_size = cap;
      options.mesh.texture.format = format;
      const GltfExportReport report = ExportLdiGltf(ldi, metadata, options);
      const std::string what = TextureFormatName(format) + " cap " + std::to_string(cap);
      EXPECT_EQ(report.texture_width, std::min(cap, 64)) << what;
      const tinygltf::Model model = LoadGlb(report.glb);
      ASSERT_FALSE(model.images.empty());
      for (const tinygltf::Image& image : model.images) {
        EXPECT_EQ(image.mimeType, TextureMimeType(format)) << what;
        // Decoded (by the loader hook) at the capped size, never beyond the cap.
        EXPECT_EQ(image.width, std::min(cap, 64)) << what;
        EXPECT_EQ(image.height, std::min(cap, 64) / 2) << what;
        EXPECT_EQ(image.image.size(), static_cast<size_t>(image.width) * image.height * 3);
      }
      for (const tinygltf::Sampler& sampler : model.samplers) EXPECT_EQ(sampler.minFilter, 9987);
    }
  }
  // JPEG at the default quality decodes close to the lossless PNG of the same texture (of
  // smooth colours, as photographs mostly are).
  Ldi smooth = ldi;
  for (int32_t i = 0; i < static_cast<int32_t>(smooth.num_samples()); ++i) {
    LdiSample& s = smooth.sample(i);
    s.rgb = {s.x / 63.0f, s.y / 31.0f, 0.5f + 0.4f * std::sin(0.2f * s.x)};
  }
  std::vector<unsigned char> decoded[2];
  for (const TextureFormat format : {TextureFormat::kPng, TextureFormat::kJpeg}) {
    GltfExportOptions options;
    options.output = dir.path() / "colours.glb";
    options.mesh.texture.format = format;
    decoded[static_cast<int>(format)] =
        LoadGlb(ExportLdiGltf(smooth, metadata, options).glb).images.at(0).image;
  }
  ASSERT_EQ(decoded[0].size(), decoded[1].size());
  double error = 0.0;
  for (size_t i = 0; i < decoded[0].size(); ++i) error += std::abs(decoded[0][i] - decoded[1][i]);
  EXPECT_LT(error / static_cast<double>(decoded[0].size()), 2.0);
}

TEST(GltfExportTest, AMissingOutputFolderIsReportedBeforeTheLdiIsRead) {
  TempDir dir;
  const fs::path not_an_ldi = dir.path() / "broken.ldi";  // A folder with no LDI in it.
  fs::create_directories(not_an_ldi);
  GltfExportOptions options;
  options.output = dir.path() / "missing" / "scene.glb";
  const std::string message = ErrorMessage([&] { ExportLdiFolderGltf(not_an_ldi, options); });
  EXPECT_NE(message.find("missing"), std::string::npos) << message;
  EXPECT_NE(message.find("does not exist"), std::string::npos) << message;
  EXPECT_EQ(message.find("broken.ldi"), std::string::npos) << message;
  // With the folder there, the broken LDI is what fails.
  options.output = dir.path() / "scene.glb";
  EXPECT_NE(ErrorMessage([&] { ExportLdiFolderGltf(not_an_ldi, options); }).find("broken.ldi"),
            std::string::npos);
  EXPECT_FALSE(fs::exists(options.output));
}

TEST(GltfExportTest, BadOutputsAreRejectedWithoutPartialFiles) {
  TempDir dir;
  const Ldi ldi = SphereLdi();
  LdiMetadata metadata;
  metadata.capture_height_m = 1.4;
  GltfExportOptions options;
  options.output = dir.path() / "scene.gltf";
  EXPECT_NE(ErrorMessage([&] { ExportLdiGltf(ldi, metadata, options); }).find(".glb"),
            std::string::npos);
  options.output = dir.path() / "missing" / "scene.glb";
  EXPECT_THROW(ExportLdiGltf(ldi, metadata, options), Error);
  EXPECT_FALSE(fs::exists(dir.path() / "missing"));
  EXPECT_TRUE(fs::is_empty(dir.path()));
}

}  // namespace
}  // namespace eyelevel
