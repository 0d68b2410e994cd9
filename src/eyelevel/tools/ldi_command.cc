#include <filesystem>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "eyelevel/pipeline/ldi_pipeline.h"
#include "eyelevel/tools/commands.h"
#include "eyelevel/tools/parse.h"
#include "eyelevel/util/error.h"
#include "eyelevel/util/log.h"

namespace eyelevel {
namespace {

struct LdiBuildArgs {
  LdiBuildRunOptions options;
  std::vector<std::filesystem::path> inputs;
  std::string depth_units = "mm";
  std::optional<double> depth_scale;
  std::string inpaint = "learned";
  BatchArgs batch;
};

// `ldi build` of many panoramas: the inpainter loads once; --depth, --labels and --boundary are
// path templates with {stem}; each LDI folder is named by --name in the output folder.
void RunLdiBuildBatch(LdiBuildArgs& args) {
  const LdiBuildRunOptions& opt = args.options;
  RefuseSingleOutput(opt.output);
  if (!opt.edges_out.empty()) throw Error("--edges-out takes one panorama, not a batch");
  BatchOptions& batch = args.batch.options;
  batch.inputs = args.inputs;
  batch.Check();
  std::vector<std::filesystem::path> files = ExpandBatchInputs(batch.inputs, batch.recursive);
  // The item's own options, with its per-file inputs filled in.
  auto options_of = [&](const BatchItem& item) {
    LdiBuildRunOptions one = opt;
    one.input = item.input;
    one.output = item.output;
    one.depth = BatchInputPath(item.input, opt.depth.string(), "--depth");
    if (!opt.labels.empty())
      one.labels = BatchInputPath(item.input, opt.labels.string(), "--labels");
    if (!opt.boundary.empty()) {
      one.boundary = BatchInputPath(item.input, opt.boundary.string(), "--boundary");
    }
    return one;
  };
  options_of(BatchItem{});  // A template without {stem} fails the whole batch, before any work.
  // A folder's depth maps, labels and boundary maps that belong to one of its panoramas are
  // that panorama's inputs, not panoramas of the batch.
  std::set<std::filesystem::path> side_inputs;
  for (const std::filesystem::path& file : files) {
    BatchItem item;
    item.input = file;
    const LdiBuildRunOptions one = options_of(item);
    for (const std::filesystem::path& side : {one.depth, one.labels, one.boundary}) {
      if (!side.empty()) side_inputs.insert(std::filesystem::absolute(side).lexically_normal());
    }
  }
  std::erase_if(files, [&](const std::filesystem::path& file) {
    return side_inputs.contains(std::filesystem::absolute(file).lexically_normal());
  });
  if (files.empty()) throw Error("no panorama found in the inputs (only their depth maps)");
  std::unique_ptr<Inpainter> inpainter;
  BatchJob job;
  job.already_done = [&](const BatchItem& item) {
    const LdiBuildRunOptions one = options_of(item);
    const std::filesystem::path manifest = item.output / "manifest.json";
    std::error_code ec;
    if (!std::filesystem::is_regular_file(manifest, ec)) return false;
    for (const std::filesystem::path& in : {one.input, one.depth, one.labels, one.boundary}) {
      if (!in.empty() && !OutputsNewerThan(in, {manifest})) return false;
    }
    return true;
  };
  job.run = [&](BatchItem& item, const AdaptStageCallback& on_stage) {
    const LdiBuildRunOptions one = options_of(item);
    if (!inpainter) {
      on_stage("load the inpainter", 0.05);
      InpainterOptions inpainter_options;
      inpainter_options.models_dir = opt.models_dir;
      inpainter = MakeInpainter(opt.inpainter, inpainter_options);
    }
    on_stage("build LDI", 0.1);
    RunLdiBuild(one, inpainter.get());
  };
  FinishBatch(
      RunBatch(files, batch, batch.name_template.empty() ? "{stem}.ldi" : batch.name_template,
               BatchNameFields{}, job),
      args.batch, "panoramas");
}

struct LdiRenderArgs {
  LdiRenderRunOptions options;
  std::string output;
  std::string sweep;
  std::string size;
  std::vector<std::string> perspectives;
  StereoArgs stereo;
  CubemapArgs cubemap;
};

// Options shared by `adapt` and `ldi build` that shape the LDI.
void AddLdiBuildOptions(CLI::App* cmd, LdiBuildOptions& o) {
  cmd->add_option("--max-shift-m", o.max_shift_m,
                  "Largest |eye shift| in metres the hidden layers are synthesized for")
      ->capture_default_str();
  cmd->add_option("--edge-disparity-jump", o.discontinuities.min_disparity_jump,
                  "Depth edge test: relative disparity jump between neighbours (0.1 = the far "
                  "side is 11% farther)")
      ->capture_default_str();
  cmd->add_option("--min-edge-px", o.discontinuities.min_edge_px,
                  "Depth edges shorter than this many pixels are dropped")
      ->capture_default_str();
}

void RegisterLdiBuild(CLI::App* ldi) {
  auto args = std::make_shared<LdiBuildArgs>();
  CLI::App* cmd = ldi->add_subcommand(
      "build",
      "Build the layered depth image of a panorama (hidden layers inpainted behind depth "
      "edges) and save it as a folder.\n"
      "Example: eyelevel ldi build pano.png --depth depth.exr --capture-height-m 1.4 -o "
      "scene.ldi\n"
      "Many panoramas: eyelevel ldi build photos/ --depth 'depths/{stem}_depth.exr' "
      "--output-dir ldis/ (as `estimate photos/ --output-dir depths/` names them)");
  LdiBuildRunOptions& o = args->options;
  cmd->add_option("input", args->inputs,
                  "Equirect panorama (2:1); with --output-dir any number of panoramas and folders")
      ->required();
  cmd->add_option("--depth", o.depth,
                  "Radial depth map (EXR metres or 16-bit PNG); in a batch a path template with "
                  "{stem} (the panorama's name without extension), e.g. depths/{stem}_depth.exr; "
                  "--labels and --boundary likewise")
      ->required();
  cmd->add_option("--depth-units", args->depth_units,
                  "Units of integer depth files: mm (default), stanford (1/512 m) or m")
      ->check(CLI::IsMember({"mm", "stanford", "m"}));
  cmd->add_option("--depth-scale", args->depth_scale, "Metres per depth unit (overrides units)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--labels", o.labels,
                  "Semantic labels (uint8 PNG, DESIGN.md classes): depth edges are cut only "
                  "where the class changes; without it, depth alone decides");
  cmd->add_option("--boundary", o.boundary,
                  "With --labels: the occlusion-boundary map of the panorama (grey PNG, 255 = 1, "
                  "as `eyelevel estimate --boundary-out` writes it); depth jumps within one class "
                  "are also cut where it fires, as `adapt` does with estimated depth");
  cmd->add_option("--inpaint", args->inpaint,
                  "Inpainter of the hidden layers: learned (partial-conv U-Nets), exemplar "
                  "(PatchMatch) or diffusion (Telea)")
      ->capture_default_str();
  cmd->add_option("--models", o.models_dir,
                  "Folder with the learned inpainter's weights (default: the shipped models/)");
  cmd->add_option("--capture-height-m", o.capture_height_m,
                  "Camera height above the floor in metres, stored for --eye-height-m / --sweep");
  AddLdiBuildOptions(cmd, o.build);
  cmd->add_option("--edges-out", o.edges_out,
                  "Also write a PNG of the depth edges (255 foreground side, 128 background "
                  "side) and of where hidden samples were added (64)");
  cmd->add_option("-o,--output", o.output, "LDI folder to write (e.g. scene.ldi; one input)");
  AddBatchOptions(cmd, args->batch,
                  "LDI folder name template with {stem} (input name without extension); default "
                  "{stem}.ldi",
                  "also take the panoramas in the subfolders of folder inputs",
                  "redo LDIs that are already done (by default an LDI whose manifest is newer "
                  "than its panorama, depth, labels and boundary map is skipped)");
  cmd->callback([args] {
    LdiBuildRunOptions& opt = args->options;
    opt.depth_read.units = ParseDepthUnits(args->depth_units);
    opt.depth_read.scale = args->depth_scale;
    opt.inpainter = ParseInpainterKind(args->inpaint);
    if (IsBatch(args->batch, args->inputs, opt.output)) return RunLdiBuildBatch(*args);
    RefuseBatchOptions(args->batch);
    if (opt.output.empty()) throw Error("no output LDI folder given (-o)");
    opt.input = args->inputs.front();
    const LdiBuildReport r = RunLdiBuild(opt);
    spdlog::info(
        "built {}: {} layers, {} samples ({} hidden) from {} depth edges in {:.2f} s "
        "(edges {:.0f} ms, regions {:.0f} ms, inpaint depth {:.0f} ms + colour {:.0f} ms)",
        opt.output.string(), r.layers, r.samples, r.stats.inpainted_samples, r.stats.edges,
        r.seconds, r.stats.discontinuity_ms, r.stats.regions_ms, r.stats.inpaint_depth_ms,
        r.stats.inpaint_color_ms);
  });
}

void RegisterLdiRender(CLI::App* ldi) {
  auto args = std::make_shared<LdiRenderArgs>();
  CLI::App* cmd = ldi->add_subcommand(
      "render",
      "Render a saved LDI at one eye shift or height, or at every eye height of a sweep.\n"
      "Examples: eyelevel ldi render scene.ldi --shift-m 0.25 -o up.png\n"
      "          eyelevel ldi render scene.ldi --sweep 1.41:1.90:0.01 -o views/");
  LdiRenderRunOptions& o = args->options;
  cmd->add_option("ldi", o.ldi, "LDI folder written by `eyelevel ldi build`")->required();
  cmd->add_option("--shift-m", o.shift_m, "Vertical eye shift DY in metres, positive = up");
  cmd->add_option("--eye-height-m", o.eye_height_m,
                  "Viewer's eye height in metres (needs the capture height)");
  cmd->add_option("--capture-height-m", o.capture_height_m,
                  "Camera height in metres (default: the one stored in the LDI)");
  cmd->add_option("--sweep", args->sweep,
                  "Render every eye height FIRST:LAST:STEP in metres (e.g. 1.41:1.90:0.01) into "
                  "the folder -o as eye_1410mm.png ...");
  cmd->add_option("--format", o.sweep_format, "Image format of sweep views: png, jpg or exr")
      ->capture_default_str();
  cmd->add_option("-o,--output", args->output,
                  "Output panorama (.png/.jpg/.exr), or the output folder with --sweep")
      ->required();
  cmd->add_option("--size", args->size, "Output panorama size WxH (2:1; default: the LDI's)");
  cmd->add_option("--hole-mask-out", o.views.hole_mask_out,
                  "Write a PNG mask (255) of the pixels nothing covered (single render)");
  cmd->add_option("--depth-out", o.views.depth_out,
                  "Write the depth seen from the new eye (EXR, metres; single render)");
  cmd->add_option("--perspective", args->perspectives,
                  "Also write a headset-like view yaw,pitch,hfov,WxH (degrees) next to each "
                  "panorama as STEM_yawY_pitchP_hfovF.EXT; repeatable")
      ->allow_extra_args(false);
  cmd->add_option("--jpeg-quality", o.views.jpeg_quality, "JPEG quality 1-100")
      ->capture_default_str();
  AddStereoOptions(cmd, args->stereo);
  AddCubemapOptions(cmd, args->cubemap);
  cmd->callback([args] {
    LdiRenderRunOptions& opt = args->options;
    if (!args->stereo.layout.empty()) opt.views.stereo = ParseStereoLayout(args->stereo.layout);
    opt.views.ipd_m = args->stereo.ipd_mm / 1000.0;
    if (!args->cubemap.layout.empty()) opt.views.cubemap = ParseCubemapLayout(args->cubemap.layout);
    opt.views.face_size = args->cubemap.face_size;
    if (!args->sweep.empty()) {
      opt.sweep = EyeHeightSweep::Parse(args->sweep);
      opt.sweep_dir = args->output;
    } else {
      opt.views.output = args->output;
    }
    if (!args->size.empty()) {
      const PixelSize size = ParsePixelSize(args->size, "--size");
      opt.views.width = size.width;
      opt.views.height = size.height;
    }
    opt.views.perspectives.clear();
    for (const std::string& text : args->perspectives) {
      opt.views.perspectives.push_back(PerspectiveCamera::Parse(text));
    }
    const LdiRenderReport r = RunLdiRender(opt);
    spdlog::info("rendered {} view(s) of {} in {:.3f} s ({:.1f} ms per view; load {:.2f} s)",
                 r.renders, opt.ldi.string(), r.render_seconds,
                 1000.0 * r.render_seconds / std::max(1, r.renders), r.load_seconds);
    for (const auto& path : r.written) spdlog::debug("wrote {}", path.string());
    spdlog::info("wrote {} file(s)", r.written.size());
  });
}

}  // namespace

void RegisterLdiCommand(CLI::App& app) {
  CLI::App* ldi = app.add_subcommand(
      "ldi", "Layered depth images: build once from a panorama, render many eye heights");
  ldi->require_subcommand(1);
  RegisterLdiBuild(ldi);
  RegisterLdiRender(ldi);
}

void AddAdaptLdiOptions(CLI::App* cmd, LdiBuildOptions& options) {
  AddLdiBuildOptions(cmd, options);
}

void AddStereoOptions(CLI::App* cmd, StereoArgs& args) {
  CLI::Option* stereo =
      cmd->add_option("--stereo", args.layout,
                      "Write omnidirectional stereo (ODS) instead of a mono panorama: both eyes "
                      "on a horizontal viewing circle, the separation faded out between 60 and "
                      "80 degrees of latitude so nothing tears at the poles; top-bottom (left "
                      "eye on top, W x 2H) or side-by-side (left eye on the left, 2W x H), "
                      "with eyelevel:StereoLayout XMP and no GPano (which would show both eyes "
                      "on one sphere); or vr-photo, a Google VR photo JPEG (Cardboard Camera "
                      "format: the left eye with GPano, the right eye's JPEG in GImage:Data of "
                      "its extended XMP). --size applies per eye; --hole-mask-out and --depth-out "
                      "are packed the same way (top-bottom for vr-photo)")
          ->check(CLI::IsMember({"top-bottom", "side-by-side", "vr-photo"}));
  cmd->add_option("--ipd-mm", args.ipd_mm,
                  "Interpupillary distance of --stereo in millimetres (1-500)")
      ->capture_default_str()
      ->needs(stereo);
}

void AddCubemapOptions(CLI::App* cmd, CubemapArgs& args) {
  CLI::Option* cubemap =
      cmd->add_option(
             "--cubemap", args.layout,
             "Write a cubemap instead of an equirect panorama, resampled bilinearly from "
             "the render: c3x2 (one 3N x 2N image, faces r l u / d f b in ffmpeg's v360 "
             "layout and orientation) or faces (six N x N files STEM_r.EXT ... STEM_b.EXT: "
             "right, left, up, down, front, back). --hole-mask-out and --depth-out "
             "follow the same layout; --perspective views are unchanged; the files get "
             "eyelevel:CubemapLayout XMP and no GPano")
          ->check(CLI::IsMember({"c3x2", "faces"}));
  cmd->add_option("--face-size", args.face_size,
                  "Cubemap face size N in pixels (default: a quarter of the panorama's width, "
                  "its resolution at the equator)")
      ->needs(cubemap);
}

}  // namespace eyelevel
