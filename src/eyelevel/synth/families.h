// Procedural scene families for the synthetic ground truth (issue: synthetic multi-height
// 360 ground truth): Manhattan rooms, corridors, parks and streets with random but plausible
// layouts. The same family and seed always give the same scene.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "eyelevel/synth/scene.h"
#include "eyelevel/synth/textures.h"

namespace eyelevel {

// room, corridor, park, street: the procedural families of generator 2 (boxes and primitives).
// home, hall, yard: the photoreal families of generator 3 (home_families.h), furnished with the
// catalogue models of Sweet Home 3D and lit by path tracing.
enum class SceneFamily { kRoom, kCorridor, kPark, kStreet, kHome, kHall, kYard };

// The procedural families (GenerateScene).
constexpr SceneFamily kAllFamilies[] = {SceneFamily::kRoom, SceneFamily::kCorridor,
                                        SceneFamily::kPark, SceneFamily::kStreet};
// The photoreal families (GeneratePhotorealScene).
constexpr SceneFamily kPhotorealFamilies[] = {SceneFamily::kHome, SceneFamily::kHall,
                                              SceneFamily::kYard};

// True for home, hall and yard.
bool IsPhotorealFamily(SceneFamily family);

const char* FamilyName(SceneFamily family);

// Parses a family name (throws Error otherwise).
SceneFamily ParseFamily(const std::string& name);

// Generates one scene. The camera stands at scene.camera_xz on the flat ground (y = 0) with at
// least 0.6 m of free space around it, so every camera height in [0.9, 2.0] m is valid.
// Procedural families only (throws Error for a photoreal one).
SynthScene GenerateScene(SceneFamily family, uint64_t seed, const TextureLibrary& textures);

}  // namespace eyelevel
