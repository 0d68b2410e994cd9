#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "eyelevel/pipeline/adapt.h"
#include "eyelevel/pipeline/batch.h"
#include "eyelevel/tools/commands.h"
#include "eyelevel/tools/parse.h"
#include "eyelevel/util/log.h"

namespace eyelevel {
namespace {

struct AdaptArgs {
  AdaptOptions options;
  std::vector<std::filesystem::path> inputs;
  BatchArgs batch;
  std::optional<double> shift_m, capture_height_m, eye_height_m;
  std::string depth_units = "mm";
  std::optional<double> depth_scale;
  std::string method = "ldi";
  std::string inpaint = "learned";
  std::vector<std::string> perspectives;
  std::string size;
  StereoArgs stereo;
  CubemapArgs cubemap;
};

}  // namespace

void RegisterAdaptCommand(CLI::App& app) {
  auto args = std::make_shared<AdaptArgs>();
  CLI::App* cmd = app.add_subcommand(
      "adapt",
      "Re-render a panorama as seen from an eye moved vertically (the viewer's eye height).\n"
      "Example: eyelevel adapt pano.jpg --capture-height-m 1.40 --eye-height-m 1.65 -o "
      "adapted.png\n"
      "Without --depth, depth and labels are estimated by the shipped network; "
      "--capture-height-m then also sets their metric scale (floor fit).\n"
      "Many panoramas: eyelevel adapt a.jpg b.jpg photos/ --capture-height-m 1.40 "
      "--eye-height-m 1.65 --output-dir adapted/ (the networks load once; a bad file is "
      "reported and the rest go on; exit code 1 when any failed)");
  AdaptOptions& o = args->options;
  cmd->add_option("input", args->inputs,
                  "Equirect panorama (2:1): PNG, JPEG, WebP, TIFF, EXR or HDR; with --output-dir "
                  "any number of panoramas and folders (their .png .jpg .jpeg .webp .tif .tiff "
                  ".exr .hdr files)")
      ->required();
  cmd->add_option("-o,--output", o.output,
                  "Adapted panorama: .png, .jpg, .webp, .tif or .exr (linear float); PNG and TIFF "
                  "are 16-bit when the input has more than 8 bits per channel (one input; a batch "
                  "uses --output-dir)");
  AddBatchOptions(cmd, args->batch,
                  "output name template with {stem} (input name without extension), {ext} (the "
                  "input's format; exr for .hdr), {shift_mm} (signed) and {eye_mm}; default "
                  "{stem}_eye{eye_mm}mm.{ext} with heights, else {stem}_shift{shift_mm}mm.{ext}",
                  "also take the panoramas in the subfolders of folder inputs",
                  "redo outputs that are already done (by default an output newer than its input "
                  "whose EyeLevel XMP records the same shift, method, stereo and cubemap layout "
                  "is skipped)");
  cmd->add_option("--shift-m", args->shift_m,
                  "Vertical eye shift DY in metres, positive = eye moves up");
  cmd->add_option("--capture-height-m", args->capture_height_m,
                  "Camera height H above the floor in metres (with --eye-height-m: DY = E - H); "
                  "also scales estimated depth so the fitted floor is H below the camera");
  cmd->add_option("--eye-height-m", args->eye_height_m, "Viewer's eye height E in metres");
  cmd->add_option("--depth", o.depth,
                  "Radial depth map of the input: float EXR in metres or 16-bit PNG (see "
                  "--depth-units); a 2:1 map of another size is resampled. Default: estimated "
                  "by the depth network (models/depth_net.pt)");
  cmd->add_option("--depth-units", args->depth_units,
                  "Units of integer depth files: mm (1 mm, 0 invalid; default), stanford (1/512 m, "
                  "65535 invalid) or m")
      ->check(CLI::IsMember({"mm", "stanford", "m"}));
  cmd->add_option("--depth-scale", args->depth_scale,
                  "Metres per depth unit; overrides --depth-units (also scales float files)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--method", args->method,
                  "Rendering method: ldi (layered depth image with inpainted hidden layers) or "
                  "parallax (mesh + hole interpolation, the paper's baseline)")
      ->capture_default_str();
  cmd->add_option("--inpaint", args->inpaint,
                  "LDI inpainter: learned (partial-conv U-Nets), exemplar (PatchMatch) or "
                  "diffusion (Telea)")
      ->capture_default_str();
  cmd->add_option("--labels", o.labels,
                  "Semantic labels (uint8 PNG, DESIGN.md classes) guiding the LDI's depth edges");
  cmd->add_option("--boundary", o.boundary,
                  "With --depth and --labels: the occlusion-boundary map of the panorama (grey "
                  "PNG, 255 = 1, as `eyelevel estimate --boundary-out` writes it); depth jumps "
                  "within one class are cut where it fires, as with estimated depth");
  cmd->add_option("--models", o.models_dir,
                  "Folder with the networks' weights (depth network and learned inpainter; "
                  "default: the shipped models/)");
  cmd->add_flag("--no-level{false}", o.level,
                "Do not level a tilted capture (by default the pitch and roll of the file's Photo "
                "Sphere XMP, or of the floor fitted to estimated depth beyond 2 degrees, are "
                "undone before the shift and redone after it)");
  cmd->add_option("--labels-out", o.labels_out,
                  "Write the semantic labels used (estimated, or the --labels file) as PNG");
  cmd->add_option("--estimated-depth-out", o.estimated_depth_out,
                  "Write the estimated depth of the input (EXR, metres; without --depth only)");
  cmd->add_option("--ldi-out", o.ldi_out,
                  "Also save the built LDI folder (render more heights with `eyelevel ldi "
                  "render`)");
  cmd->add_option("--export-glb", o.export_glb,
                  "Also export the LDI as a glTF binary (+ NAME.json manifest) for the web / VR "
                  "viewer (`eyelevel serve`); needs --capture-height-m");
  AddGltfMeshOptions(cmd, o.export_mesh);  // The mesh and textures of --export-glb.
  AddAdaptLdiOptions(cmd, o.ldi);
  cmd->add_option(
         "--max-depth-slope", o.max_depth_slope,
         "Parallax discontinuity threshold: neighbours whose relative depth change per radian "
         "exceeds this are disconnected (tan of the surface's angle to the ray)")
      ->capture_default_str();
  cmd->add_option("--size", args->size, "Output panorama size WxH (2:1; default: the input size)");
  cmd->add_option("--hole-mask-out", o.hole_mask_out,
                  "Write a PNG mask (255) of the pixels the shift disoccluded");
  cmd->add_option("--depth-out", o.depth_out,
                  "Write the depth seen from the new eye (EXR, metres)");
  cmd->add_option("--perspective", args->perspectives,
                  "Also write a headset-like view yaw,pitch,hfov,WxH (degrees; yaw > 0 turns "
                  "right, pitch > 0 looks up) as OUTPUT_STEM_yawY_pitchP_hfovF.EXT; repeatable")
      ->allow_extra_args(false);
  cmd->add_option("--jpeg-quality", o.jpeg_quality, "JPEG and WebP quality 1-100")
      ->capture_default_str();
  AddStereoOptions(cmd, args->stereo);
  AddCubemapOptions(cmd, args->cubemap);
  cmd->add_option("--inspect-out", o.inspect_out,
                  "Also write a PNG contact sheet of what the run saw and made, in the frame of "
                  "the shift (levelled when the capture was), 2 tiles per row: input | depth "
                  "(near pale yellow to far blue, sky black); labels | occlusion-boundary "
                  "probability; depth edges (foreground red, background across the cut cyan) | "
                  "first hidden layer over the dimmed input; adapted view | its disoccluded "
                  "pixels (magenta). Grey tiles: not available (parallax has no edges or layers)");
  cmd->add_option("--inspect-tile-width", o.inspect_tile_width,
                  "Width in pixels of each tile of --inspect-out (height: half of it)")
      ->capture_default_str();
  cmd->callback([args] {
    AdaptOptions& opt = args->options;
    opt.shift_m = ResolveShift(args->shift_m, args->capture_height_m, args->eye_height_m);
    opt.capture_height_m = args->capture_height_m;
    opt.method = ParseAdaptMethod(args->method);
    opt.inpainter = ParseInpainterKind(args->inpaint);
    opt.depth_read.units = ParseDepthUnits(args->depth_units);
    opt.depth_read.scale = args->depth_scale;
    if (!args->size.empty()) {
      const PixelSize size = ParsePixelSize(args->size, "--size");
      opt.width = size.width;
      opt.height = size.height;
    }
    if (!args->stereo.layout.empty()) opt.stereo = ParseStereoLayout(args->stereo.layout);
    opt.ipd_m = args->stereo.ipd_mm / 1000.0;
    if (!args->cubemap.layout.empty()) opt.cubemap = ParseCubemapLayout(args->cubemap.layout);
    opt.face_size = args->cubemap.face_size;
    opt.perspectives.clear();
    for (const std::string& text : args->perspectives) {
      opt.perspectives.push_back(PerspectiveCamera::Parse(text));
    }
    if (IsBatch(args->batch, args->inputs, opt.output)) {
      RefuseSingleOutput(opt.output);
      args->batch.options.inputs = args->inputs;
      FinishBatch(RunAdaptBatch(opt, args->batch.options), args->batch, "panoramas");
      return;
    }
    RefuseBatchOptions(args->batch);
    opt.input = args->inputs.front();
    const AdaptReport report = RunAdapt(opt);
    spdlog::info("adapted {} for a shift of {:+.3f} m in {:.2f} s ({:.2f}% disoccluded)",
                 opt.input.string(), opt.shift_m, report.seconds, 100.0 * report.hole_fraction);
    for (const auto& path : report.written) spdlog::info("wrote {}", path.string());
  });
}

}  // namespace eyelevel
