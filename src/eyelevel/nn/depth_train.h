// Training of the multitask depth + semantics network (paper Sec. 4.1) on `eyelevel synth` data:
// `eyelevel train depth`. Torch-free interface.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "eyelevel/image/image.h"

namespace eyelevel {

// One panorama of the training set at the network's resolution.
struct DepthSample {
  std::vector<uint8_t> rgb;     // H x 2H x 3 sRGB, interleaved.
  std::vector<float> depth_m;   // Radial metres; +inf sky, NaN invalid.
  std::vector<uint8_t> labels;  // DESIGN.md classes.
  std::string family;           // room, corridor, park, street (from the folder name).
};

struct DepthDataSet {
  int height = 0;  // Rows; width = 2 x height.
  std::vector<DepthSample> train, val;
  int train_scenes = 0, val_scenes = 0;
};

// Reads every view (rgb.png, depth.exr, labels.png) of every scene folder of `data_dir`, sorted
// by name, downsampled to height x 2 height (colour by area, depth and labels by the nearest
// pixel, so depth never blends across edges); the last `val_scenes` scenes are held out. Scenes
// beyond `max_scenes` (0 = all) are skipped. Throws Error when the folder holds no views.
DepthDataSet LoadDepthDataSet(const std::filesystem::path& data_dir, int height, int val_scenes,
                              int max_scenes = 0);

// What AugmentDepthSample adds beyond yaw, mirror and colour jitter (the v1 augmentations).
struct DepthAugmentOptions {
  double max_tilt_deg = 0.0;  // Pitch and roll, each uniform in +-max_tilt_deg (0 = none).
  double max_noise = 0.0;     // Sensor noise: Gaussian, sigma uniform in [0, max_noise] (sRGB).
};

// Sphere-respecting augmentation of one sample in place: yaw (a circular column shift), a
// left-right mirror, colour/exposure jitter, and with `extra` a small camera tilt (the sphere
// rotated and resampled: colour bilinear, depth and labels nearest; radial depth is unchanged by
// a rotation) and sensor noise. Deterministic for a seed.
void AugmentDepthSample(DepthSample& sample, int height, uint64_t seed,
                        const DepthAugmentOptions& extra = {});

// Where the occlusion-boundary head should fire: both pixels of every 4-neighbour link (across
// the +-180 degree seam too, never over a pole) whose depths jump like a discontinuity of the
// LDI (ldi/discontinuities.h defaults): |1/d_a - 1/d_b| > min_disparity_jump x the larger
// disparity and > min_disparity_abs (1/m); or one side is sky (+inf) and the other a finite depth.
// NaN (invalid) pixels have no boundary. Returns height x 2 height values of 0 or 1.
struct BoundaryTargetOptions {
  double min_disparity_jump = 0.10;
  double min_disparity_abs = 0.02;
};
std::vector<uint8_t> BoundaryTargets(const std::vector<float>& depth_m, int height,
                                     const BoundaryTargetOptions& options = {});

struct DepthTrainOptions {
  std::filesystem::path data_dir;  // `eyelevel synth` folder.
  // Validation scenes from this separate `eyelevel synth` folder (all of its scenes, data_dir
  // then trains on all of its own); empty = the last val_scenes of data_dir.
  std::filesystem::path val_data_dir;
  std::filesystem::path output;    // Weights with the best validation delta < 1.25.
  std::filesystem::path work_dir;  // Checkpoints and val.csv; empty = output + ".work".
  std::string branches = "both";   // both | equirect | cubemap (the ablations).
  int height = 128;                // Network input rows (a multiple of 64).
  int stem_width = 32;
  std::vector<int64_t> widths = {48, 64, 96, 128};
  int steps = 3000;      // Optimizer steps in total (a resumed run continues to this).
  int batch = 4;         // Panoramas per step.
  double lr = 3e-4;      // Adam learning rate, as the paper.
  double lr_min = -1.0;  // < 0: constant lr; else cosine decay from lr to lr_min over steps.
  // Linear warm-up over the first steps (fine-tuning: Adam's first steps move every weight by
  // about lr whatever its gradient, which throws a trained network far off).
  int warmup_steps = 0;
  uint64_t seed = 1;           // Seeds initialisation, batch order and augmentation.
  bool resume = false;         // Continue from work_dir's checkpoint.
  std::filesystem::path init;  // Start from these weights (fresh optimizer); empty = random.
  int val_every = 250;         // Validation + checkpoint period in steps.
  int val_scenes = 8;          // Last scenes held out for validation.
  int max_scenes = 0;          // Use at most this many scenes (0 = all).
  int max_val_views = 64;      // Validation views used (the first ones).
  double aux_weight = 0.5;     // Weight of each branch's own depth loss (the fused one has 1).
  // Network v2: the occlusion-boundary head and the structure losses (0 = off).
  bool boundary = false;         // Train an occlusion-boundary head (BoundaryTargets).
  double silog_weight = 0.0;     // Scale-invariant log loss on the fused depth.
  double gradient_weight = 0.0;  // Multi-scale gradient matching on the fused depth.
  double boundary_weight = 1.0;  // Boundary cross-entropy (with `boundary`).
  DepthAugmentOptions augment;   // Tilt and noise augmentation.

  // Throws Error on bad values (naming the option).
  void Check() const;
};

// Learning rate at `step` of a run of `options.steps`: constant, or cosine from lr to lr_min;
// times (step + 1) / warmup_steps during the warm-up.
double DepthLearningRate(const DepthTrainOptions& options, int64_t step);

// Validation numbers of one evaluation.
struct DepthValidation {
  double abs_rel = 0, rmse = 0, rmse_log = 0, delta1 = 0, delta2 = 0, delta3 = 0;
  double label_accuracy = 0;  // Pixel accuracy of the predicted classes.
  // Boundary head at probability 0.5 against BoundaryTargets, pixel for pixel (0 without head).
  double boundary_precision = 0, boundary_recall = 0;
};

struct DepthTrainReport {
  int64_t parameters = 0;
  int steps_run = 0;
  double seconds = 0;
  int best_step = 0;
  DepthValidation best;  // Of the weights written to options.output.
  std::string device;    // cpu or cuda.
};

// Trains (CUDA when LibTorch finds a GPU, else CPU), validates every val_every steps (appended to
// work_dir/val.csv), checkpoints, and writes the best weights to options.output.
DepthTrainReport RunDepthTraining(const DepthTrainOptions& options);

}  // namespace eyelevel
