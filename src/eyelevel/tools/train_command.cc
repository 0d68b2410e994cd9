// `eyelevel train`: trains the learned inpainter's networks on the synthetic data set.

#include <array>
#include <memory>
#include <string>

#include "eyelevel/nn/depth_train.h"
#include "eyelevel/nn/inpaint_train.h"
#include "eyelevel/tools/commands.h"
#include "eyelevel/util/log.h"

namespace eyelevel {
namespace {

struct TrainArgs {
  InpaintTrainOptions options;
  std::string data;
  std::string output;
  std::string work_dir;
  std::string cache;
  std::string features;
};

// Adds the options shared by the three networks to `cmd`.
void AddCommonOptions(CLI::App* cmd, TrainArgs& a, int default_steps, double default_lr) {
  a.options.steps = default_steps;
  a.options.lr = default_lr;
  cmd->add_option("--data", a.data,
                  "Synthetic data set folder written by `eyelevel synth` (its last --val-scenes "
                  "scenes are held out for validation)")
      ->required();
  cmd->add_option("-o,--output", a.output, "Weight file to write (.pt)")->required();
  cmd->add_option("--steps", a.options.steps, "Optimizer steps in total")
      ->check(CLI::Range(1, 10000000))
      ->capture_default_str();
  cmd->add_option("--batch", a.options.batch, "Crops per step")
      ->check(CLI::Range(1, 256))
      ->capture_default_str();
  cmd->add_option("--crop", a.options.crops.size, "Crop size in pixels (a multiple of 32)")
      ->check(CLI::Range(32, 512))
      ->capture_default_str();
  cmd->add_option("--lr", a.options.lr,
                  "Adam learning rate (cosine-decayed to a tenth of it by the last step)")
      ->check(CLI::Range(1e-7, 1.0))
      ->capture_default_str();
  cmd->add_option("--seed", a.options.seed,
                  "Seed of initialisation, batch sampling and flips (the crops use --crop-seed)")
      ->capture_default_str();
  cmd->add_flag("--resume", a.options.resume,
                "Continue from the checkpoint in --work-dir (same options; runs up to --steps)");
  cmd->add_option("--init", a.options.init,
                  "Start from these weights instead of a fresh initialisation (fine-tuning; not "
                  "with --resume)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--work-dir", a.work_dir,
                  "Folder for checkpoints, val.csv (validation curve) and telea.csv (default: "
                  "<output>.work)");
  cmd->add_option("--cache", a.cache,
                  "Crop cache file, rebuilt when missing or cut with other options (default: "
                  "<data>/inpaint_crops_<crop>.bin)");
  cmd->add_option("--val-every", a.options.val_every, "Validate and checkpoint every N steps")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--val-crops", a.options.max_val_crops, "Validation crops used (at most)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--val-scenes", a.options.crops.val_scenes,
                  "Scenes (the last ones by folder name) held out for validation")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--crops-per-view", a.options.crops.crops_per_view,
                  "Crops cut from each shifted view, centred near its disoccluded pixels")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--crop-seed", a.options.crops.seed,
                  "Seed of crop placement, hole dilation and strokes")
      ->capture_default_str();
  cmd->add_option("--max-scenes", a.options.crops.max_scenes, "Use at most N scenes (0 = all)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
}

void AddSubcommand(CLI::App& train, const std::string& name, const std::string& help,
                   InpaintTrainTarget target, int default_steps, double default_lr) {
  auto args = std::make_shared<TrainArgs>();
  args->options.target = target;
  CLI::App* cmd = train.add_subcommand(name, help);
  AddCommonOptions(cmd, *args, default_steps, default_lr);
  if (target != InpaintTrainTarget::kFeatures) {
    cmd->add_option("--valid-weight", args->options.valid_weight,
                    "Weight of the L1 loss on context pixels (the hole L1 has weight 1)")
        ->check(CLI::NonNegativeNumber)
        ->capture_default_str();
  }
  if (target == InpaintTrainTarget::kColor) {
    cmd->add_option("--features", args->features,
                    "Frozen feature network of the perceptual and style losses (default: "
                    "inpaint_features.pt beside --output)");
    cmd->add_option("--perceptual-weight", args->options.perceptual_weight,
                    "Weight of the perceptual loss (L1 between feature activations)")
        ->check(CLI::NonNegativeNumber)
        ->capture_default_str();
    cmd->add_option("--style-weight", args->options.style_weight,
                    "Weight of the style loss (L1 between Gram matrices of the activations)")
        ->check(CLI::NonNegativeNumber)
        ->capture_default_str();
  }
  cmd->callback([args] {
    InpaintTrainOptions options = args->options;
    options.data_dir = args->data;
    options.output = args->output;
    options.work_dir = args->work_dir;
    options.cache = args->cache;
    options.features = args->features;
    const InpaintTrainReport report = RunInpaintTraining(options);
    if (options.target == InpaintTrainTarget::kFeatures) {
      spdlog::info("trained {} parameters in {:.1f} min: validation pixel accuracy {:.4f}",
                   report.parameters, report.seconds / 60.0, report.feature_accuracy);
    } else if (options.target == InpaintTrainTarget::kDepth) {
      spdlog::info(
          "trained {} parameters in {:.1f} min: hole disparity L1 {:.4f} (Telea {:.4f}), abs rel "
          "{:.4f} (Telea {:.4f})",
          report.parameters, report.seconds / 60.0, report.validation.depth_disp_l1,
          report.telea.depth_disp_l1, report.validation.depth_abs_rel, report.telea.depth_abs_rel);
    } else {
      spdlog::info(
          "trained {} parameters in {:.1f} min: hole L1 {:.4f} (Telea {:.4f}), PSNR {:.2f} dB "
          "(Telea {:.2f})",
          report.parameters, report.seconds / 60.0, report.validation.color_l1,
          report.telea.color_l1, report.validation.color_psnr_db, report.telea.color_psnr_db);
    }
  });
}

void AddDepthSubcommand(CLI::App& train) {
  auto o = std::make_shared<DepthTrainOptions>();
  // data, output, work dir, validation data.
  auto paths = std::make_shared<std::array<std::string, 4>>();
  CLI::App* cmd = train.add_subcommand(
      "depth",
      "Train the multitask depth + semantics network (equirect and cubemap branches fused; "
      "BerHu + cross-entropy; CUDA when available, else CPU)");
  cmd->add_option("--data", (*paths)[0],
                  "Synthetic data set folder written by `eyelevel synth` (every view of every "
                  "scene; its last --val-scenes scenes are held out for validation, unless "
                  "--val-data is given)")
      ->required();
  cmd->add_option("--val-data", (*paths)[3],
                  "Validate on every view of this separate `eyelevel synth` folder instead (then "
                  "every scene of --data trains); weights are selected on it")
      ->check(CLI::ExistingDirectory);
  cmd->add_option("-o,--output", (*paths)[1],
                  "Weight file to write (.pt): the weights with the best validation delta<1.25")
      ->required();
  cmd->add_option("--work-dir", (*paths)[2],
                  "Folder for checkpoints and val.csv (default: <output>.work)");
  cmd->add_option("--branches", o->branches,
                  "both (the full model), equirect or cubemap (the ablations)")
      ->check(CLI::IsMember({"both", "equirect", "cubemap"}))
      ->capture_default_str();
  cmd->add_option("--height", o->height, "Network input rows (width = 2 x rows; a multiple of 64)")
      ->capture_default_str();
  cmd->add_option("--stem-width", o->stem_width, "Channels of the rectangular-filter stem")
      ->capture_default_str();
  cmd->add_option("--widths", o->widths, "Encoder stage widths (one per stride-2 stage)")
      ->delimiter(',')
      ->capture_default_str();
  cmd->add_option("--steps", o->steps, "Optimizer steps in total")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--batch", o->batch, "Panoramas per step")
      ->check(CLI::Range(1, 64))
      ->capture_default_str();
  cmd->add_option("--lr", o->lr, "Adam learning rate (the paper's 3e-4)")
      ->check(CLI::Range(1e-7, 1.0))
      ->capture_default_str();
  cmd->add_option("--lr-min", o->lr_min,
                  "Decay the learning rate from --lr to this along a cosine over --steps "
                  "(default: constant --lr)")
      ->check(CLI::Range(0.0, 1.0));
  cmd->add_option("--warmup-steps", o->warmup_steps,
                  "Raise the learning rate linearly over the first N steps (for fine-tuning)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_option("--init", o->init,
                  "Start from these weights with a fresh optimizer, e.g. to train "
                  "models/depth_net.pt longer: same --branches, --stem-width and --widths; "
                  "another --height and an added --boundary head keep every weight that fits")
      ->check(CLI::ExistingFile);
  cmd->add_option("--seed", o->seed, "Seed of initialisation, batch order and augmentation")
      ->capture_default_str();
  cmd->add_flag("--resume", o->resume,
                "Continue from the checkpoint in --work-dir (same options; runs up to --steps)");
  cmd->add_option("--val-every", o->val_every, "Validate and checkpoint every N steps")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--val-scenes", o->val_scenes, "Scenes (the last ones by name) held out")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--val-views", o->max_val_views, "Validation views used (at most)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--max-scenes", o->max_scenes, "Use at most N scenes (0 = all)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_option("--aux-weight", o->aux_weight,
                  "Weight of each branch's own depth loss when both are fused (the fused depth "
                  "has weight 1)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_flag("--boundary", o->boundary,
                "Network v2: add the occlusion-boundary head (trained on the true depth "
                "discontinuities of the views; used by the LDI's edge finding)");
  cmd->add_option("--boundary-weight", o->boundary_weight,
                  "Weight of the boundary head's class-balanced cross-entropy")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_option("--silog-weight", o->silog_weight,
                  "Weight of the scale-invariant log loss (lambda 0.85) on the fused depth "
                  "(0 = off, the paper's losses only)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_option("--gradient-weight", o->gradient_weight,
                  "Weight of the 4-scale gradient-matching loss on log depth (0 = off)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_option("--max-tilt-deg", o->augment.max_tilt_deg,
                  "Augmentation: random camera pitch and roll, each uniform in +-this (degrees)")
      ->check(CLI::Range(0.0, 20.0))
      ->capture_default_str();
  cmd->add_option("--max-noise", o->augment.max_noise,
                  "Augmentation: Gaussian sensor noise, sigma uniform in [0, this] (sRGB 0-1)")
      ->check(CLI::Range(0.0, 0.2))
      ->capture_default_str();
  cmd->callback([o, paths] {
    DepthTrainOptions options = *o;
    options.data_dir = (*paths)[0];
    options.output = (*paths)[1];
    options.work_dir = (*paths)[2];
    options.val_data_dir = (*paths)[3];
    const DepthTrainReport r = RunDepthTraining(options);
    spdlog::info(
        "trained {} parameters on {} in {:.1f} min: best validation (step {}) AbsRel {:.3f}, "
        "RMSE {:.3f} m, delta1 {:.3f}, labels {:.3f}",
        r.parameters, r.device, r.seconds / 60.0, r.best_step, r.best.abs_rel, r.best.rmse,
        r.best.delta1, r.best.label_accuracy);
  });
}

}  // namespace

void RegisterTrainCommand(CLI::App& app) {
  CLI::App* train = app.add_subcommand(
      "train",
      "Train the networks on synthetic data: the multitask depth network and the learned "
      "inpainter's (see models/MODEL_CARD.md)");
  train->require_subcommand(1);
  AddDepthSubcommand(*train);
  AddSubcommand(*train, "inpaint-features",
                "Train the feature network of the colour losses (semantic segmentation of crops)",
                InpaintTrainTarget::kFeatures, 600, 1e-3);
  AddSubcommand(*train, "inpaint-depth",
                "Train the depth inpainting U-Net (masked L1 on normalised disparity)",
                InpaintTrainTarget::kDepth, 3000, 6e-4);
  AddSubcommand(*train, "inpaint-color",
                "Train the colour inpainting U-Net (L1 + perceptual + style; needs the feature "
                "network)",
                InpaintTrainTarget::kColor, 2000, 6e-4);
}

}  // namespace eyelevel
