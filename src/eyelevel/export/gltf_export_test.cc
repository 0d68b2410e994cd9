#include "eyelevel/export/gltf_export.h"

#include <gtest/gtest.h>
#include <meshoptimizer.h>
#include <tiny_gltf.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>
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

// tinygltf 2.7 cannot read EXT_meshopt_compression: the tests that load a glb with it export
// with GeometryCompression::kNone (the compressed geometry is checked with ReadGlb below).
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
  options.mesh.geometry_compression = GeometryCompression::kNone;  // For tinygltf's loader.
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
  options.mesh.geometry_compression = GeometryCompression::kNone;  // For tinygltf's loader.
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
      options.mesh.geometry_compression = GeometryCompression::kNone;  // For tinygltf's loader.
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
    options.mesh.geometry_compression = GeometryCompression::kNone;  // For tinygltf's loader.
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

// A glb's JSON chunk and BIN chunk data (glTF 2.0 section 4.4).
struct Glb {
  nlohmann::json json;
  std::string bin;
};

Glb ReadGlb(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const auto u32 = [&](size_t at) {
    uint32_t v = 0;
    std::memcpy(&v, bytes.data() + at, 4);
    return v;
  };
  Glb glb;
  EXPECT_EQ(bytes.compare(0, 4, "glTF"), 0);
  EXPECT_EQ(u32(4), 2u);
  EXPECT_EQ(u32(8), bytes.size());
  const uint32_t json_length = u32(12);
  EXPECT_EQ(u32(16), 0x4E4F534Au);  // JSON
  EXPECT_EQ(json_length % 4, 0u);
  glb.json = nlohmann::json::parse(bytes.substr(20, json_length));
  const size_t bin_at = 20 + json_length;
  EXPECT_EQ(u32(bin_at + 4), 0x004E4942u);  // BIN
  glb.bin = bytes.substr(bin_at + 8, u32(bin_at));
  return glb;
}

// The bytes of bufferView `view`: straight from the BIN chunk, or decoded with meshoptimizer
// when it carries EXT_meshopt_compression (after checking the extension object).
std::vector<unsigned char> ViewBytes(const Glb& glb, int view) {
  const nlohmann::json& v = glb.json.at("bufferViews").at(view);
  const size_t length = v.at("byteLength").get<size_t>();
  std::vector<unsigned char> out(length);
  if (!v.contains("extensions")) {
    EXPECT_EQ(v.at("buffer"), 0);
    const size_t offset = v.value("byteOffset", size_t{0});
    EXPECT_LE(offset + length, glb.bin.size());
    std::memcpy(out.data(), glb.bin.data() + offset, length);
    return out;
  }
  const nlohmann::json& m = v.at("extensions").at("EXT_meshopt_compression");
  EXPECT_EQ(v.at("buffer"), 1);  // The fallback buffer.
  EXPECT_LE(v.value("byteOffset", size_t{0}) + length,
            glb.json.at("buffers").at(1).at("byteLength").get<size_t>());
  EXPECT_EQ(m.at("buffer"), 0);
  const size_t offset = m.at("byteOffset").get<size_t>(), size = m.at("byteLength").get<size_t>();
  const size_t count = m.at("count").get<size_t>(), stride = m.at("byteStride").get<size_t>();
  EXPECT_EQ(count * stride, length);
  EXPECT_EQ(stride % 4, 0u);
  EXPECT_FALSE(m.contains("filter"));  // No lossy filter: the data is stored as is.
  EXPECT_LE(offset + size, glb.bin.size());
  const auto* src = reinterpret_cast<const unsigned char*>(glb.bin.data() + offset);
  const std::string mode = m.at("mode");
  if (mode == "TRIANGLES") {
    EXPECT_EQ(count % 3, 0u);
    EXPECT_EQ(meshopt_decodeIndexBuffer(out.data(), count, stride, src, size), 0);
  } else {
    EXPECT_EQ(mode, "ATTRIBUTES");
    EXPECT_EQ(meshopt_decodeVertexBuffer(out.data(), count, stride, src, size), 0);
  }
  return out;
}

// One triangle as its corners' position and uv bits, rotated so the smallest corner comes first
// (same winding).
using Corner = std::array<uint32_t, 5>;
using Triangle = std::array<Corner, 3>;

// The triangles of every layer mesh (in mesh order), sorted, with the accessors' bounds checked.
std::vector<std::vector<Triangle>> MeshTriangles(const Glb& glb) {
  std::vector<std::vector<Triangle>> meshes;
  for (const nlohmann::json& mesh : glb.json.at("meshes")) {
    const nlohmann::json& primitive = mesh.at("primitives").at(0);
    const nlohmann::json& accessors = glb.json.at("accessors");
    const nlohmann::json& pa = accessors.at(primitive.at("attributes").at("POSITION").get<int>());
    const nlohmann::json& ua = accessors.at(primitive.at("attributes").at("TEXCOORD_0").get<int>());
    const nlohmann::json& ia = accessors.at(primitive.at("indices").get<int>());
    const std::vector<unsigned char> p = ViewBytes(glb, pa.at("bufferView"));
    const std::vector<unsigned char> uv = ViewBytes(glb, ua.at("bufferView"));
    const std::vector<unsigned char> idx = ViewBytes(glb, ia.at("bufferView"));
    const size_t nv = pa.at("count").get<size_t>();
    EXPECT_EQ(p.size(), nv * 12);
    EXPECT_EQ(uv.size(), ua.at("count").get<size_t>() * 8);
    EXPECT_EQ(ua.at("count").get<size_t>(), nv);
    EXPECT_EQ(idx.size(), ia.at("count").get<size_t>() * 4);
    std::vector<float> positions(nv * 3);
    std::memcpy(positions.data(), p.data(), p.size());
    for (int c = 0; c < 3; ++c) {  // Exact accessor bounds, as glTF requires.
      float lo = positions[c], hi = positions[c];
      for (size_t i = 0; i < nv; ++i) {
        lo = std::min(lo, positions[3 * i + c]);
        hi = std::max(hi, positions[3 * i + c]);
      }
      EXPECT_EQ(pa.at("min").at(c).get<float>(), lo);
      EXPECT_EQ(pa.at("max").at(c).get<float>(), hi);
    }
    std::vector<uint32_t> indices(idx.size() / 4);
    std::memcpy(indices.data(), idx.data(), idx.size());
    std::vector<Triangle> triangles;
    for (size_t t = 0; t + 2 < indices.size(); t += 3) {
      Triangle tri;
      for (int c = 0; c < 3; ++c) {
        const uint32_t i = indices[t + c];
        EXPECT_LT(i, nv);
        if (i >= nv) return {};
        std::memcpy(tri[c].data(), p.data() + 12 * i, 12);
        std::memcpy(tri[c].data() + 3, uv.data() + 8 * i, 8);
      }
      std::rotate(tri.begin(), std::min_element(tri.begin(), tri.end()), tri.end());
      triangles.push_back(tri);
    }
    std::sort(triangles.begin(), triangles.end());
    meshes.push_back(triangles);
  }
  return meshes;
}

// A 256 x 128 LDI of a room-like scene (a box around the eye, a sky window, a pillar in front of
// the wall whose depth edge makes hidden layers).
Ldi BoxLdi() {
  const int w = 256, h = 128;
  ImageF rgb(w, h, 3);
  DepthMap depth(w, h, 1);
  LabelMap labels(w, h, 1);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const LonLat ll = EquirectPixelToLonLat(x, y, w, h);
      const Eigen::Vector3d d = LonLatToDirection(ll);
      const double t =
          1.0 / std::max({std::abs(d.x()) / 3.0, std::abs(d.y()) / 1.5, std::abs(d.z()) / 2.5});
      const bool sky = ll.lat > DegToRad(50.0) && std::abs(ll.lon) < DegToRad(30.0);
      const bool pillar = std::abs(ll.lon - 1.0) < 0.15 && ll.lat < 0.3;
      depth.at(x, y) =
          sky ? std::numeric_limits<float>::infinity() : static_cast<float>(pillar ? 1.2 : t);
      labels.at(x, y) = sky ? 4 : (ll.lat < -0.6 ? 1 : 3);
      for (int c = 0; c < 3; ++c) {
        rgb.at(x, y, c) = static_cast<float>((x * (c + 1) + 5 * y) % 97) / 96.0f;
      }
    }
  }
  return Ldi::FromImage(rgb, ColorEncoding::kSrgb, depth, labels);
}

TEST(GltfExportTest, MeshoptGeometryDecodesExactlyToTheUncompressedGeometryAndIsSmaller) {
  TempDir dir;
  LdiMetadata metadata;
  metadata.capture_height_m = 1.4;
  for (const Ldi& ldi : {SphereLdi(), BoxLdi()}) {
    GltfExportOptions options;
    options.output = dir.path() / "plain.glb";
    options.mesh.geometry_compression = GeometryCompression::kNone;
    const GltfExportReport plain = ExportLdiGltf(ldi, metadata, options);
    options.output = dir.path() / "meshopt.glb";
    options.mesh.geometry_compression = GeometryCompression::kMeshopt;
    const GltfExportReport compressed = ExportLdiGltf(ldi, metadata, options);
    EXPECT_EQ(GltfExportOptions{}.mesh.geometry_compression, GeometryCompression::kMeshopt);
    EXPECT_EQ(compressed.triangles, plain.triangles);
    EXPECT_LT(compressed.glb_bytes, plain.glb_bytes * 2 / 3);

    const Glb a = ReadGlb(plain.glb), b = ReadGlb(compressed.glb);
    EXPECT_FALSE(a.json.contains("extensionsRequired"));
    EXPECT_EQ(a.json.at("extensionsUsed"), nlohmann::json({"KHR_materials_unlit"}));
    EXPECT_EQ(a.json.at("buffers").size(), 1u);
    EXPECT_EQ(b.json.at("extensionsUsed"),
              nlohmann::json({"KHR_materials_unlit", "EXT_meshopt_compression"}));
    EXPECT_EQ(b.json.at("extensionsRequired"), nlohmann::json({"EXT_meshopt_compression"}));
    // Buffer 0 is the BIN chunk; buffer 1 the fallback: no data, no uri, marked as such.
    const nlohmann::json& buffers = b.json.at("buffers");
    ASSERT_EQ(buffers.size(), 2u);
    const size_t bin_bytes = buffers[0].at("byteLength").get<size_t>();
    EXPECT_LE(bin_bytes, b.bin.size());
    EXPECT_LT(b.bin.size() - bin_bytes, 4u);  // The chunk's padding.
    EXPECT_FALSE(buffers[1].contains("uri"));
    EXPECT_EQ(buffers[1].at("extensions"),
              nlohmann::json::parse(R"({"EXT_meshopt_compression": {"fallback": true}})"));
    // Every geometry view is compressed, with its mode; the images are stored as they are.
    int compressed_views = 0;
    for (const nlohmann::json& view : b.json.at("bufferViews")) {
      if (!view.contains("extensions")) continue;
      ++compressed_views;
      const std::string mode = view["extensions"]["EXT_meshopt_compression"].at("mode");
      EXPECT_EQ(mode, view.at("target") == 34963 ? "TRIANGLES" : "ATTRIBUTES");
    }
    EXPECT_EQ(compressed_views, 3 * static_cast<int>(b.json.at("meshes").size()));
    for (const nlohmann::json& image : b.json.at("images")) {
      EXPECT_FALSE(b.json["bufferViews"][image.at("bufferView").get<int>()].contains("extensions"));
    }
    EXPECT_EQ(a.json.at("images").size(), b.json.at("images").size());
    for (size_t i = 0; i < a.json.at("images").size(); ++i) {
      EXPECT_EQ(ViewBytes(a, a.json["images"][i].at("bufferView")),
                ViewBytes(b, b.json["images"][i].at("bufferView")));
    }
    // The decoded geometry: the same triangles with bit-identical corners, mesh by mesh.
    const std::vector<std::vector<Triangle>> ta = MeshTriangles(a), tb = MeshTriangles(b);
    ASSERT_EQ(ta.size(), tb.size());
    for (size_t k = 0; k < ta.size(); ++k) {
      EXPECT_EQ(static_cast<int64_t>(ta[k].size()), plain.triangles_per_layer[k]);
      EXPECT_TRUE(ta[k] == tb[k]) << "layer " << k;
    }
    std::ifstream in(compressed.manifest);
    EXPECT_EQ(nlohmann::json::parse(in).at("geometry_compression"), "meshopt");
  }
}

TEST(GltfExportTest, WithoutCompressionTheBinaryChunkHoldsTheMeshVerbatim) {
  TempDir dir;
  const Ldi ldi = BoxLdi();
  LdiMetadata metadata;
  metadata.capture_height_m = 1.4;
  GltfExportOptions options;
  options.output = dir.path() / "plain.glb";
  options.mesh.geometry_compression = GeometryCompression::kNone;
  const GltfExportReport report = ExportLdiGltf(ldi, metadata, options);
  LdiMeshOptions mesh_options = options.mesh;
  mesh_options.capture_height_m = 1.4;
  const LdiMesh mesh = BuildLdiMesh(ldi, mesh_options);
  const Glb glb = ReadGlb(report.glb);
  // The old layout: per layer, positions, uvs, indices and the texture, each 4-byte aligned, in
  // one buffer, the geometry bytes exactly BuildLdiMesh's arrays.
  std::string expected;
  const auto append = [&](const void* data, size_t size) {
    while (expected.size() % 4 != 0) expected.push_back('\0');
    expected.append(static_cast<const char*>(data), size);
  };
  int image = 0;
  for (const LayerMesh& layer : mesh.layers) {
    if (layer.num_triangles() == 0) continue;
    append(layer.positions.data(), layer.positions.size() * 4);
    append(layer.uvs.data(), layer.uvs.size() * 4);
    append(layer.indices.data(), layer.indices.size() * 4);
    const std::vector<unsigned char> texture =
        ViewBytes(glb, glb.json.at("images").at(image++).at("bufferView"));
    EXPECT_EQ(texture, EncodeTexture(layer.texture, mesh_options.texture).bytes);
    append(texture.data(), texture.size());
  }
  EXPECT_GE(image, 1);
  while (expected.size() % 4 != 0) expected.push_back('\0');
  EXPECT_TRUE(glb.bin == expected) << glb.bin.size() << " vs " << expected.size();
  EXPECT_FALSE(glb.json.dump().find("meshopt") != std::string::npos);
}

TEST(GltfExportTest, GeometryCompressionNamesParse) {
  EXPECT_EQ(ParseGeometryCompression("none"), GeometryCompression::kNone);
  EXPECT_EQ(ParseGeometryCompression("meshopt"), GeometryCompression::kMeshopt);
  EXPECT_EQ(GeometryCompressionName(GeometryCompression::kMeshopt), "meshopt");
  EXPECT_NE(ErrorMessage([] { ParseGeometryCompression("draco"); }).find("--geometry-compression"),
            std::string::npos);
}

}  // namespace
}  // namespace eyelevel
