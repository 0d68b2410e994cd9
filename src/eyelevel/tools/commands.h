// Subcommands of the `eyelevel` binary. Each Register* adds its subcommand to the app and sets
// the callback that fills the library's options struct and runs it; the CLI holds no logic.
#pragma once

#include <string>

#include <CLI/CLI.hpp>

#include "eyelevel/export/ldi_mesh.h"
#include "eyelevel/ldi/builder.h"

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

// Adds the glTF mesh options shared by `export` and `adapt --export-glb` to `cmd`.
void AddGltfMeshOptions(CLI::App* cmd, LdiMeshOptions& mesh);

}  // namespace eyelevel
