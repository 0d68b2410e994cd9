// Subcommands of the `eyelevel` binary. Each Register* adds its subcommand to the app and sets
// the callback that fills the library's options struct and runs it; the CLI holds no logic.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "eyelevel/export/ldi_mesh.h"
#include "eyelevel/ldi/builder.h"
#include "eyelevel/pipeline/batch.h"

namespace eyelevel {

void RegisterAdaptCommand(CLI::App& app);
void RegisterCompareCommand(CLI::App& app);
void RegisterSynthCommand(CLI::App& app);
void RegisterEvalCommand(CLI::App& app);
void RegisterTrainCommand(CLI::App& app);
void RegisterLdiCommand(CLI::App& app);
void RegisterEstimateCommand(CLI::App& app);
void RegisterExportCommand(CLI::App& app);
void RegisterServeCommand(CLI::App& app);

// Adds the LDI construction options shared by `adapt` and `ldi build` to `cmd`.
void AddAdaptLdiOptions(CLI::App* cmd, LdiBuildOptions& options);

// The stereo output options shared by `adapt` and `ldi render`, as given.
struct StereoArgs {
  std::string layout;  // Empty = mono.
  double ipd_mm = 64.0;
};
// Adds --stereo and --ipd-mm to `cmd`.
void AddStereoOptions(CLI::App* cmd, StereoArgs& args);

// The cubemap output options shared by `adapt` and `ldi render`, as given.
struct CubemapArgs {
  std::string layout;  // Empty = equirect.
  int face_size = 0;   // 0 = a quarter of the panorama's width.
};
// Adds --cubemap and --face-size to `cmd`.
void AddCubemapOptions(CLI::App* cmd, CubemapArgs& args);

// The batch options shared by `adapt`, `estimate`, `ldi build` and `export`, as given.
struct BatchArgs {
  BatchOptions options;  // The command fills in the inputs.
  bool json = false;
};
// Adds --output-dir, --name (its help says `name_help`), --recursive (`recursive_help`), --force
// (`force_help`: what counts as done) and --json to `cmd`.
void AddBatchOptions(CLI::App* cmd, BatchArgs& args, const std::string& name_help,
                     const std::string& recursive_help, const std::string& force_help);
// Whether a command line asks for a batch: --output-dir, several inputs, or a folder (other than
// an LDI) with no -o (`output`, empty when not given).
bool IsBatch(const BatchArgs& args, const std::vector<std::filesystem::path>& inputs,
             const std::filesystem::path& output);
// Throws Error when a single run is given a batch-only option.
void RefuseBatchOptions(const BatchArgs& args);
// Throws Error when a batch is given a single-run output path (-o).
void RefuseSingleOutput(const std::filesystem::path& output);
// Logs the summary of `report`, prints it as JSON with --json, and throws Error when any item
// failed ("N of M <noun> failed (listed above)"), so the command exits with 1.
void FinishBatch(const BatchReport& report, const BatchArgs& args, const std::string& noun);

// Adds the glTF mesh options shared by `export` and `adapt --export-glb` to `cmd`.
void AddGltfMeshOptions(CLI::App* cmd, LdiMeshOptions& mesh);

}  // namespace eyelevel
