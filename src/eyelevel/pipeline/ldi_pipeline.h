// `eyelevel ldi build` and `eyelevel ldi render`: build the LDI of a panorama once, save it, and
// render it at one eye shift or a sweep of eye heights (like the paper's 141-190 cm set).
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "eyelevel/image/io.h"
#include "eyelevel/inpaint/inpainter.h"
#include "eyelevel/ldi/builder.h"
#include "eyelevel/pipeline/adapt.h"

namespace eyelevel {

struct LdiBuildRunOptions {
  std::filesystem::path input;   // Equirect panorama (2:1).
  std::filesystem::path depth;   // Its radial depth map.
  DepthReadOptions depth_read;   // How integer depth files convert to metres.
  std::filesystem::path labels;  // Optional semantic labels guiding the edges.
  // Optional occlusion-boundary map (`estimate --boundary-out`, see LoadBoundaryMap): with the
  // labels, depth jumps inside one class are cut where it fires, as `adapt` does.
  std::filesystem::path boundary;
  std::filesystem::path output;  // The LDI folder to write (SCENE.ldi).
  InpainterKind inpainter = InpainterKind::kLearned;
  std::string models_dir;                  // Learned weights; empty = the shipped models/.
  std::optional<double> capture_height_m;  // Stored in the manifest for --eye-height-m renders.
  LdiBuildOptions build;
  // Optional: a PNG showing the depth edges (255 on foreground edge pixels, 128 on the
  // background pixels across their cuts) and, per layer > 0, where hidden samples were added
  // (64).
  std::filesystem::path edges_out;

  // Throws Error on missing or inconsistent options.
  void Check() const;
};

struct LdiBuildReport {
  LdiBuildStats stats;
  int layers = 0;
  size_t samples = 0;
  double seconds = 0.0;
};

// Builds and saves the LDI of options.input. `inpainter` (may be null) is used instead of
// loading options.inpainter's networks again (a batch loads them once).
LdiBuildReport RunLdiBuild(const LdiBuildRunOptions& options, const Inpainter* inpainter = nullptr);

// An inclusive range of eye heights "FIRST:LAST:STEP" in metres.
struct EyeHeightSweep {
  double first_m = 0.0;
  double last_m = 0.0;
  double step_m = 0.01;
  // Parses "1.41:1.90:0.01"; throws Error on bad text (LAST < FIRST, STEP <= 0, > 10000 views).
  static EyeHeightSweep Parse(const std::string& text);
  // The heights, first to last (last included when the step lands on it within 1e-9).
  std::vector<double> Heights() const;
};

struct LdiRenderRunOptions {
  std::filesystem::path ldi;  // LDI folder written by `ldi build`.
  // Either one shift (or eye height) and `views.output` a file, or a sweep and `sweep_dir`.
  std::optional<double> shift_m;
  std::optional<double> eye_height_m;
  std::optional<double> capture_height_m;  // Overrides the manifest's capture height.
  std::optional<EyeHeightSweep> sweep;
  std::filesystem::path sweep_dir;   // Folder for sweep views "eye_1410mm.png" ...
  std::string sweep_format = "png";  // Extension of sweep views: png, jpg or exr.
  ViewOutputs views;                 // Output panorama (single render), size, extras.

  void Check() const;
};

struct LdiRenderReport {
  std::vector<std::filesystem::path> written;
  double load_seconds = 0.0;
  double render_seconds = 0.0;  // All renders together (without writing).
  int renders = 0;
};

LdiRenderReport RunLdiRender(const LdiRenderRunOptions& options);

}  // namespace eyelevel
