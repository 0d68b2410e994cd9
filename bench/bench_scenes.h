// Inputs shared by the benchmark programs.
#pragma once

#include "eyelevel/synth/families.h"
#include "eyelevel/synth/tracer.h"

namespace eyelevel::bench {

inline constexpr double kRoomCaptureHeightM = 1.5;

// One 1024x512 capture of a generated furnished room (seed 11) from 1.5 m, traced once per
// process: the input of the LDI and export benchmarks.
inline const TracedView& RoomCapture() {
  static const TracedView view = [] {
    const TextureLibrary textures = TextureLibrary::Load(TextureLibrary::DefaultFolders());
    const SynthScene scene = GenerateScene(SceneFamily::kRoom, 11, textures);
    const SceneTracer tracer(scene, textures);
    TraceOptions options;
    options.width = 1024;
    options.height = 512;
    return tracer.Render(
        Eigen::Vector3d(scene.camera_xz.x(), kRoomCaptureHeightM, scene.camera_xz.y()), options);
  }();
  return view;
}

}  // namespace eyelevel::bench
