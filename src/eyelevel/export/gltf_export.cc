#include "eyelevel/export/gltf_export.h"

#define TINYGLTF_IMPLEMENTATION
#include <meshoptimizer.h>
#include <tiny_gltf.h>

#include <algorithm>
#include <chrono>
#include <cstring>
#include <fstream>
#include <limits>
#include <sstream>

#include <nlohmann/json.hpp>

#include "eyelevel/export/texture.h"
#include "eyelevel/util/error.h"
#include "eyelevel/util/fs.h"

namespace eyelevel {
namespace {

namespace fs = std::filesystem;

// glTF enums (glTF 2.0 specification, section 5).
constexpr int kArrayBuffer = 34962;
constexpr int kElementArrayBuffer = 34963;
constexpr int kLinear = 9729;
constexpr int kLinearMipmapLinear = 9987;  // Trilinear: viewers build the mipmaps on upload.
constexpr int kRepeat = 10497;
constexpr int kClampToEdge = 33071;
constexpr char kUnlit[] = "KHR_materials_unlit";
constexpr char kMeshopt[] = "EXT_meshopt_compression";
constexpr int kGeometryBuffer = 1;  // The meshopt fallback buffer (no data) of the geometry.

// The EXT_meshopt_compression object of one compressed bufferView (written into the glb's JSON
// after tinygltf serialized the model, since tinygltf 2.7 drops bufferView extensions).
struct MeshoptView {
  int view = -1;  // The bufferView (in the fallback buffer, with the uncompressed size).
  size_t byte_offset = 0, byte_length = 0;  // Of the compressed bytes in buffer 0.
  size_t byte_stride = 0, count = 0;
  const char* mode = "";  // "ATTRIBUTES" or "TRIANGLES".
};

// The state of a meshopt-compressed export: the fallback buffer's size and the views to patch.
struct MeshoptState {
  size_t fallback_bytes = 0;
  std::vector<MeshoptView> views;
};

// Appends `bytes` to the single buffer (4-byte aligned) and returns a view of them.
int AddBufferView(tinygltf::Model& model, const void* bytes, size_t size, int target) {
  std::vector<unsigned char>& data = model.buffers[0].data;
  while (data.size() % 4 != 0) data.push_back(0);
  tinygltf::BufferView view;
  view.buffer = 0;
  view.byteOffset = data.size();
  view.byteLength = size;
  view.target = target;
  const auto* p = static_cast<const unsigned char*>(bytes);
  data.insert(data.end(), p, p + size);
  model.bufferViews.push_back(view);
  return static_cast<int>(model.bufferViews.size()) - 1;
}

// Appends `count` elements of `stride` bytes compressed by meshoptimizer to buffer 0 and returns
// a view of their uncompressed size in the fallback buffer, recording its extension object.
int AddMeshoptBufferView(tinygltf::Model& model, MeshoptState& meshopt, const void* elements,
                         size_t count, size_t stride, bool triangles, int target) {
  std::vector<unsigned char> encoded;
  if (triangles) {
    encoded.resize(meshopt_encodeIndexBufferBound(count, count));
    encoded.resize(meshopt_encodeIndexBuffer(encoded.data(), encoded.size(),
                                             static_cast<const unsigned int*>(elements), count));
  } else {
    encoded.resize(meshopt_encodeVertexBufferBound(count, stride));
    encoded.resize(
        meshopt_encodeVertexBuffer(encoded.data(), encoded.size(), elements, count, stride));
  }
  if (encoded.empty()) throw Error("meshoptimizer could not encode a geometry buffer");
  std::vector<unsigned char>& data = model.buffers[0].data;
  while (data.size() % 4 != 0) data.push_back(0);
  MeshoptView m;
  m.byte_offset = data.size();
  m.byte_length = encoded.size();
  m.byte_stride = stride;
  m.count = count;
  m.mode = triangles ? "TRIANGLES" : "ATTRIBUTES";
  data.insert(data.end(), encoded.begin(), encoded.end());
  tinygltf::BufferView view;
  view.buffer = kGeometryBuffer;
  view.byteOffset = meshopt.fallback_bytes;
  view.byteLength = count * stride;
  view.target = target;
  meshopt.fallback_bytes += (view.byteLength + 3) / 4 * 4;
  model.bufferViews.push_back(view);
  m.view = static_cast<int>(model.bufferViews.size()) - 1;
  meshopt.views.push_back(m);
  return m.view;
}

int AddAccessor(tinygltf::Model& model, int view, int component, int type, size_t count) {
  tinygltf::Accessor accessor;
  accessor.bufferView = view;
  accessor.componentType = component;
  accessor.type = type;
  accessor.count = count;
  model.accessors.push_back(accessor);
  return static_cast<int>(model.accessors.size()) - 1;
}

// Adds layer `k` as a mesh with its texture (encoded as `texture` says), material and node; with
// `meshopt`, its geometry is compressed (vertices and triangles reordered for the vertex cache
// first, unused vertices dropped; the same triangles with the same corners).
void AddLayer(tinygltf::Model& model, const LayerMesh& layer, int k,
              const TextureOptions& texture_options, MeshoptState* meshopt) {
  const std::string name = "layer_" + std::to_string(k);
  // Geometry.
  const std::vector<float>* layer_positions = &layer.positions;
  const std::vector<float>* layer_uvs = &layer.uvs;
  const std::vector<uint32_t>* layer_indices = &layer.indices;
  std::vector<float> reordered_positions, reordered_uvs;
  std::vector<uint32_t> reordered_indices;
  if (meshopt) {
    const size_t n = layer.indices.size(), nv = static_cast<size_t>(layer.num_vertices());
    reordered_indices.resize(n);
    meshopt_optimizeVertexCache(reordered_indices.data(), layer.indices.data(), n, nv);
    std::vector<unsigned int> remap(nv);
    const size_t used =
        meshopt_optimizeVertexFetchRemap(remap.data(), reordered_indices.data(), n, nv);
    meshopt_remapIndexBuffer(reordered_indices.data(), reordered_indices.data(), n, remap.data());
    reordered_positions.resize(used * 3);
    meshopt_remapVertexBuffer(reordered_positions.data(), layer.positions.data(), nv,
                              3 * sizeof(float), remap.data());
    reordered_uvs.resize(used * 2);
    meshopt_remapVertexBuffer(reordered_uvs.data(), layer.uvs.data(), nv, 2 * sizeof(float),
                              remap.data());
    layer_positions = &reordered_positions;
    layer_uvs = &reordered_uvs;
    layer_indices = &reordered_indices;
  }
  const auto add_view = [&](const void* elements, size_t count, size_t stride, bool triangles,
                            int target) {
    return meshopt
               ? AddMeshoptBufferView(model, *meshopt, elements, count, stride, triangles, target)
               : AddBufferView(model, elements, count * stride, target);
  };
  const int positions =
      AddAccessor(model,
                  add_view(layer_positions->data(), layer_positions->size() / 3, 3 * sizeof(float),
                           /*triangles=*/false, kArrayBuffer),
                  TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC3, layer_positions->size() / 3);
  std::vector<double> lo(3, std::numeric_limits<double>::infinity()),
      hi(3, -std::numeric_limits<double>::infinity());
  for (size_t i = 0; i < layer_positions->size(); ++i) {
    lo[i % 3] = std::min<double>(lo[i % 3], (*layer_positions)[i]);
    hi[i % 3] = std::max<double>(hi[i % 3], (*layer_positions)[i]);
  }
  model.accessors[positions].minValues = lo;
  model.accessors[positions].maxValues = hi;
  const int uvs =
      AddAccessor(model,
                  add_view(layer_uvs->data(), layer_uvs->size() / 2, 2 * sizeof(float),
                           /*triangles=*/false, kArrayBuffer),
                  TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC2, layer_uvs->size() / 2);
  const int indices = AddAccessor(
      model,
      add_view(layer_indices->data(), layer_indices->size(), sizeof(uint32_t),
               /*triangles=*/true, kElementArrayBuffer),
      TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT, TINYGLTF_TYPE_SCALAR, layer_indices->size());

  // Texture (PNG or JPEG in the binary chunk), unlit double-sided material.
  const EncodedTexture encoded = EncodeTexture(layer.texture, texture_options);
  tinygltf::Image image;
  image.name = name;
  image.mimeType = encoded.mime_type;
  image.bufferView = AddBufferView(model, encoded.bytes.data(), encoded.bytes.size(), 0);
  model.bufferViews.back().target = 0;
  model.images.push_back(image);
  tinygltf::Texture texture;
  texture.sampler = 0;
  texture.source = static_cast<int>(model.images.size()) - 1;
  model.textures.push_back(texture);
  tinygltf::Material material;
  material.name = name;
  material.doubleSided = true;
  material.pbrMetallicRoughness.baseColorTexture.index =
      static_cast<int>(model.textures.size()) - 1;
  material.pbrMetallicRoughness.metallicFactor = 0.0;
  material.pbrMetallicRoughness.roughnessFactor = 1.0;
  material.extensions[kUnlit] = tinygltf::Value(tinygltf::Value::Object());
  model.materials.push_back(material);

  tinygltf::Primitive primitive;
  primitive.attributes["POSITION"] = positions;
  primitive.attributes["TEXCOORD_0"] = uvs;
  primitive.indices = indices;
  primitive.material = static_cast<int>(model.materials.size()) - 1;
  primitive.mode = TINYGLTF_MODE_TRIANGLES;
  tinygltf::Mesh mesh;
  mesh.name = name;
  mesh.primitives.push_back(primitive);
  model.meshes.push_back(mesh);
  tinygltf::Node node;
  node.name = name;
  node.mesh = static_cast<int>(model.meshes.size()) - 1;
  model.nodes.push_back(node);
}

std::string GeneratorName() { return std::string("eyelevel ") + EYELEVEL_VERSION; }

uint32_t ReadU32(const std::string& bytes, size_t at) {
  uint32_t v = 0;
  std::memcpy(&v, bytes.data() + at, 4);  // glb is little-endian, as are our targets.
  return v;
}

void AppendU32(std::string& bytes, uint32_t v) {
  bytes.append(reinterpret_cast<const char*>(&v), 4);
}

// The glb of `model` with the EXT_meshopt_compression objects of `meshopt` added to its JSON
// chunk: the fallback buffer (no data) and each compressed bufferView's extension.
std::string MeshoptGlb(const tinygltf::Model& model, const MeshoptState& meshopt) {
  std::ostringstream stream;
  tinygltf::TinyGLTF writer;
  if (!writer.WriteGltfSceneToStream(&model, stream, /*prettyPrint=*/false,
                                     /*writeBinary=*/true)) {
    throw Error("could not serialize the glTF binary");
  }
  const std::string glb = stream.str();
  // glb layout (glTF 2.0 section 4.4): 12-byte header, JSON chunk, BIN chunk.
  if (glb.size() < 20 || glb.compare(0, 4, "glTF") != 0) throw Error("malformed glb from tinygltf");
  const uint32_t json_length = ReadU32(glb, 12);
  nlohmann::json json = nlohmann::json::parse(glb.substr(20, json_length));
  json["buffers"][kGeometryBuffer] = {
      {"byteLength", meshopt.fallback_bytes},
      {"extensions", {{kMeshopt, {{"fallback", true}}}}},
  };
  for (const MeshoptView& m : meshopt.views) {
    json["bufferViews"][m.view]["extensions"][kMeshopt] = {
        {"buffer", 0},
        {"byteOffset", m.byte_offset},
        {"byteLength", m.byte_length},
        {"byteStride", m.byte_stride},
        {"count", m.count},
        {"mode", m.mode},
    };
  }
  std::string content = json.dump();
  while (content.size() % 4 != 0) content.push_back(' ');
  const std::string bin = glb.substr(20 + json_length);  // The BIN chunk, header included.
  std::string out = "glTF";
  AppendU32(out, 2);
  AppendU32(out, static_cast<uint32_t>(12 + 8 + content.size() + bin.size()));
  AppendU32(out, static_cast<uint32_t>(content.size()));
  AppendU32(out, 0x4E4F534Au);  // "JSON"
  out += content;
  out += bin;
  return out;
}

}  // namespace

void GltfExportOptions::Check() const {
  if (output.empty()) throw Error("an output .glb path is required (-o)");
  if (LowerExtension(output) != ".glb") {
    throw Error(output.string() + ": the output must be a .glb file");
  }
  if (capture_height_m && !(*capture_height_m > 0.0 && *capture_height_m < 100.0)) {
    throw Error("--capture-height-m must be in (0, 100) m");
  }
  LdiMeshOptions m = mesh;
  m.capture_height_m = capture_height_m.value_or(1.0);
  m.Check();
}

fs::path SceneManifestPath(const fs::path& glb) {
  fs::path manifest = glb;
  manifest.replace_extension(".json");
  return manifest;
}

GltfExportReport ExportLdiGltf(const Ldi& ldi, const LdiMetadata& metadata,
                               const GltfExportOptions& options) {
  options.Check();
  const auto t0 = std::chrono::steady_clock::now();
  const std::optional<double> height =
      options.capture_height_m ? options.capture_height_m : metadata.capture_height_m;
  if (!height) {
    throw Error(
        "the LDI stores no capture height: pass --capture-height-m (the camera's height above "
        "the floor, which places the scene's floor at y = 0)");
  }
  LdiMeshOptions mesh_options = options.mesh;
  mesh_options.capture_height_m = *height;
  const LdiMesh mesh = BuildLdiMesh(ldi, mesh_options);

  // Model: one scene, one node + mesh + texture per non-empty layer.
  tinygltf::Model model;
  model.asset.version = "2.0";
  model.asset.generator = GeneratorName();
  model.extensionsUsed.push_back(kUnlit);
  model.buffers.emplace_back();
  const bool compress = mesh_options.geometry_compression == GeometryCompression::kMeshopt;
  MeshoptState meshopt;
  if (compress) {
    model.extensionsUsed.push_back(kMeshopt);
    model.extensionsRequired.push_back(kMeshopt);
    model.buffers.emplace_back();  // The fallback buffer (kGeometryBuffer), filled in MeshoptGlb.
  }
  tinygltf::Sampler sampler;
  sampler.magFilter = kLinear;
  // Mipmapped minification, so distant and oblique surfaces do not shimmer in a headset; the
  // textures need not be powers of two (export/texture.h).
  sampler.minFilter = kLinearMipmapLinear;
  sampler.wrapS = kRepeat;
  sampler.wrapT = kClampToEdge;
  model.samplers.push_back(sampler);
  tinygltf::Scene scene;
  scene.name = fs::path(options.output).stem().string();
  GltfExportReport report;
  for (size_t k = 0; k < mesh.layers.size(); ++k) {
    const LayerMesh& layer = mesh.layers[k];
    report.triangles_per_layer.push_back(layer.num_triangles());
    report.vertices += layer.num_vertices();
    if (layer.num_triangles() == 0) continue;
    AddLayer(model, layer, static_cast<int>(k), mesh_options.texture,
             compress ? &meshopt : nullptr);
    if (report.texture_width == 0) {
      report.texture_width = layer.texture.width();
      report.texture_height = layer.texture.height();
    }
    scene.nodes.push_back(static_cast<int>(model.nodes.size()) - 1);
  }
  model.scenes.push_back(scene);
  model.defaultScene = 0;
  report.triangles = mesh.num_triangles();
  report.full_resolution_triangles = mesh.full_resolution_triangles;
  report.lifted_floor_samples = mesh.lifted_floor_samples;
  tinygltf::Value::Object extras;
  extras["capture_height_m"] = tinygltf::Value(*height);
  extras["sky_radius_m"] = tinygltf::Value(mesh_options.sky_radius_m);
  extras["ldi_width"] = tinygltf::Value(ldi.width());
  extras["ldi_height"] = tinygltf::Value(ldi.height());
  model.asset.extras = tinygltf::Value(extras);

  // Files: the binary, then the manifest that points at it.
  report.glb = options.output;
  report.manifest = SceneManifestPath(options.output);
  WriteAtomically(report.glb, [&](const fs::path& tmp) {
    if (compress) {
      const std::string glb = MeshoptGlb(model, meshopt);
      std::ofstream out(tmp, std::ios::binary);
      out.write(glb.data(), static_cast<std::streamsize>(glb.size()));
      if (!out) throw Error(report.glb.string() + ": could not write the glTF binary");
      return;
    }
    tinygltf::TinyGLTF writer;
    if (!writer.WriteGltfSceneToFile(&model, tmp.string(), /*embedImages=*/true,
                                     /*embedBuffers=*/true, /*prettyPrint=*/false,
                                     /*writeBinary=*/true)) {
      throw Error(report.glb.string() + ": could not write the glTF binary");
    }
  });
  report.glb_bytes = static_cast<int64_t>(fs::file_size(report.glb));
  nlohmann::json manifest = {
      {"format", kSceneManifestFormat},
      {"version", kSceneManifestVersion},
      {"name", scene.name},
      {"glb", report.glb.filename().string()},
      {"capture_height_m", *height},
      {"units", "m"},
      {"up", "+Y"},
      {"forward", "-Z"},
      {"origin", "floor below the capture position"},
      {"sky_radius_m", mesh_options.sky_radius_m},
      {"ldi_width", ldi.width()},
      {"ldi_height", ldi.height()},
      {"layers", ldi.num_layers()},
      {"triangles", report.triangles},
      {"triangles_per_layer", report.triangles_per_layer},
      {"full_resolution_triangles", report.full_resolution_triangles},
      {"simplify_tolerance_deg", mesh_options.simplify_tolerance_deg},
      {"texture_format", TextureFormatName(mesh_options.texture.format)},
      {"texture_width", report.texture_width},
      {"texture_height", report.texture_height},
      {"geometry_compression", GeometryCompressionName(mesh_options.geometry_compression)},
      {"lifted_floor_samples", report.lifted_floor_samples},
      {"source", options.source.empty() ? metadata.source : options.source},
      {"ldi_source", metadata.source},
      {"inpainter", metadata.inpainter},
      {"generator", GeneratorName()},
  };
  WriteAtomically(report.manifest, [&](const fs::path& tmp) {
    std::ofstream out(tmp);
    out << manifest.dump(2) << "\n";
    if (!out) throw Error(report.manifest.string() + ": could not write the manifest");
  });
  report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return report;
}

GltfExportReport ExportLdiFolderGltf(const fs::path& ldi_dir, const GltfExportOptions& options) {
  options.Check();
  CheckOutputPath(options.output, {ldi_dir});
  CheckOutputPath(SceneManifestPath(options.output), {ldi_dir});
  LdiMetadata metadata;
  const Ldi ldi = LoadLdi(ldi_dir, &metadata);
  GltfExportOptions o = options;
  if (o.source.empty()) o.source = ldi_dir.string();
  return ExportLdiGltf(ldi, metadata, o);
}

}  // namespace eyelevel
