// `eyelevel export`: an LDI folder as a glTF 2.0 binary + manifest for the web / VR viewer.

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "eyelevel/export/gltf_export.h"
#include "eyelevel/export/texture.h"
#include "eyelevel/tools/commands.h"
#include "eyelevel/util/error.h"
#include "eyelevel/util/log.h"

namespace eyelevel {

void AddGltfMeshOptions(CLI::App* cmd, LdiMeshOptions& mesh) {
  cmd->add_option("--simplify-deg", mesh.simplify_tolerance_deg,
                  "Merge planar cells while the mesh moves by less than this angle in degrees, "
                  "seen from eyes up to 0.5 m from the camera (0 = two triangles per pixel)")
      ->capture_default_str();
  cmd->add_option("--max-block-deg", mesh.max_block_deg,
                  "Largest merged block in degrees (a power-of-two pixel count; 0 = no merging)")
      ->capture_default_str();
  cmd->add_option("--sky-radius-m", mesh.sky_radius_m,
                  "Radius of the sphere the sky (infinite depth) is placed on, in metres")
      ->capture_default_str();
  cmd->add_option("--max-texture", mesh.texture.max_size,
                  "Largest layer texture side in texels, 16-16384; wider LDIs get downscaled "
                  "textures (aspect kept; the default suits Quest-class headsets)")
      ->capture_default_str();
  cmd->add_option_function<std::string>(
         "--texture-format",
         [&mesh](const std::string& text) { mesh.texture.format = ParseTextureFormat(text); },
         "Layer texture encoding: jpeg (default; lossy, a fraction of the size) or png "
         "(lossless)")
      ->check(CLI::IsMember({"jpeg", "jpg", "png"}));
  cmd->add_option("--texture-quality", mesh.texture.jpeg_quality,
                  "JPEG quality of the layer textures, 1-100 (--texture-format jpeg)")
      ->capture_default_str();
  cmd->add_option_function<std::string>(
         "--geometry-compression",
         [&mesh](const std::string& text) {
           mesh.geometry_compression = ParseGeometryCompression(text);
         },
         "Mesh geometry encoding in the glb: meshopt (default; lossless EXT_meshopt_compression "
         "with float32 positions, decoded by the viewer, several times smaller) or none (plain "
         "buffers, for glTF tools without the extension)")
      ->check(CLI::IsMember({"none", "meshopt"}));
}

void RegisterExportCommand(CLI::App& app) {
  auto ldis = std::make_shared<std::vector<std::filesystem::path>>();
  auto options = std::make_shared<GltfExportOptions>();
  auto height = std::make_shared<std::optional<double>>();
  auto batch = std::make_shared<BatchArgs>();
  CLI::App* cmd = app.add_subcommand(
      "export",
      "Export an LDI (from `eyelevel ldi build` or `adapt --ldi-out`) as a glTF 2.0 binary for "
      "the web / VR viewer: +Y up, metres, origin on the floor below the camera, one textured "
      "unlit mesh per layer (mipmapped JPEG or PNG textures, at most --max-texture texels a "
      "side); a manifest NAME.json is written beside NAME.glb.\n"
      "Example: eyelevel export room.ldi -o scenes/room.glb && eyelevel serve scenes\n"
      "Many LDIs: eyelevel export ldis/ --output-dir scenes/ (every LDI folder in ldis/)");
  cmd->add_option("ldi", *ldis,
                  "LDI folder; with --output-dir any number of LDI folders and folders holding "
                  "them")
      ->required()
      ->check(CLI::ExistingDirectory);
  cmd->add_option("-o,--output", options->output,
                  "Output .glb (the manifest goes beside it; one LDI)");
  cmd->add_option("--capture-height-m", *height,
                  "Camera height above the floor in metres (default: the one stored in the LDI)");
  AddGltfMeshOptions(cmd, options->mesh);
  AddBatchOptions(cmd, *batch,
                  "glb name template with {stem} (the LDI folder's name without extension); "
                  "default {stem}.glb",
                  "also look for LDI folders deeper in the subfolders of folder inputs",
                  "redo exports that are already done (by default a glb and manifest newer "
                  "than the LDI's manifest are skipped)");
  cmd->callback([ldis, options, height, batch] {
    options->capture_height_m = *height;
    if (IsBatch(*batch, *ldis, options->output)) {
      RefuseSingleOutput(options->output);
      BatchOptions& b = batch->options;
      b.inputs = *ldis;
      b.Check();
      const std::vector<std::filesystem::path> folders = ExpandLdiInputs(b.inputs, b.recursive);
      BatchJob job;
      job.already_done = [](const BatchItem& item) {
        const std::vector<std::filesystem::path> outputs = {item.output,
                                                            SceneManifestPath(item.output)};
        std::error_code ec;
        for (const auto& output : outputs) {
          if (!std::filesystem::is_regular_file(output, ec)) return false;
        }
        return OutputsNewerThan(item.input / "manifest.json", outputs);
      };
      job.run = [&](BatchItem& item, const AdaptStageCallback& on_stage) {
        GltfExportOptions one = *options;
        one.output = item.output;
        on_stage("export", 0.1);
        ExportLdiFolderGltf(item.input, one);
      };
      FinishBatch(RunBatch(folders, b, b.name_template.empty() ? "{stem}.glb" : b.name_template,
                           BatchNameFields{}, job),
                  *batch, "LDIs");
      return;
    }
    RefuseBatchOptions(*batch);
    if (options->output.empty()) throw Error("no output .glb given (-o)");
    const GltfExportReport r = ExportLdiFolderGltf(ldis->front(), *options);
    std::string per_layer;
    for (int64_t t : r.triangles_per_layer) {
      per_layer += (per_layer.empty() ? "" : " + ") + std::to_string(t);
    }
    spdlog::info(
        "exported {}: {} triangles ({}; {} before merging planar cells), {} vertices, {}x{} {} "
        "textures, {} hidden samples lifted onto the floor, {:.1f} MB in {:.2f} s; manifest {}",
        r.glb.string(), r.triangles, per_layer, r.full_resolution_triangles, r.vertices,
        r.texture_width, r.texture_height, TextureFormatName(options->mesh.texture.format),
        r.lifted_floor_samples, r.glb_bytes / 1e6, r.seconds, r.manifest.string());
  });
}

}  // namespace eyelevel
