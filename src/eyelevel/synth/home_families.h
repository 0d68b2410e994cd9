// The photoreal scene families of generator 3: scenes people photograph with 360 cameras.
//   home: one to four rooms on a floor plan of cells (L, T and U shapes, rooms joined by doors),
//         ceilings of varied height, sloped or with beams, furnished by room type (bedroom, living
//         room, kitchen, bathroom, office) with Sweet Home 3D catalogue models against the walls,
//         tables with chairs, rugs, things on surfaces, mirrors; windows are portals onto an HDRI;
//         ceiling panels and lamps are area lights.
//   hall: large open-plan spaces (lobbies, halls) with high ceilings and columns.
//   yard: outdoors among houses, trees, plants, fences, people and vehicles under an HDRI sky.
// The camera stands where tripods stand: 1.2-1.8 m above the floor (y = 0), with at least
// 0.6 m of free space around it, sometimes near a wall or in a doorway.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "eyelevel/image/image.h"
#include "eyelevel/synth/catalogue.h"
#include "eyelevel/synth/environment.h"
#include "eyelevel/synth/families.h"
#include "eyelevel/synth/scene.h"
#include "eyelevel/synth/textures.h"

namespace eyelevel {

// The assets scenes draw on: the furniture catalogue and the environment HDRIs.
class SceneAssets {
 public:
  // Reads the catalogues and HDRIs (empty lists: the defaults of scripts/setup-deps.sh). Throws
  // Error naming a file that is missing or corrupt; Error too when no catalogue or HDRI is found.
  static SceneAssets Load(const std::vector<std::filesystem::path>& catalogues = {},
                          const std::vector<std::filesystem::path>& hdris = {});

  const FurnitureCatalogue& catalogue() const { return catalogue_; }
  int num_environments() const { return static_cast<int>(hdris_.size()); }
  const std::string& environment_name(int index) const { return names_.at(index); }
  // Index of the HDRI named `name` (file stem), or -1.
  int FindEnvironment(const std::string& name) const;
  // HDRI `index` with its radiance scaled so the mean of its upper hemisphere is `mean`, turned
  // by yaw_rad.
  std::shared_ptr<const EnvironmentMap> Environment(int index, float mean, double yaw_rad) const;

 private:
  FurnitureCatalogue catalogue_;
  std::vector<ImageF> hdris_;  // Linear RGB, at most 512 x 256.
  std::vector<float> upper_mean_;
  std::vector<std::string> names_;
};

// One photoreal scene; the same family, seed and assets always give the same scene. Records the
// catalogue entries it uses in scene.models_used and the HDRI in scene.environment_name.
SynthScene GeneratePhotorealScene(SceneFamily family, uint64_t seed, const TextureLibrary& textures,
                                  const SceneAssets& assets);

// Places catalogue model `entry` (its mesh scaled to the catalogue size, front facing +Z) in the
// scene: turned by yaw_rad about +Y, its base centre at `base`. One object per material, all with
// the given instance id and the entry's label. A lamp's light sources become small emissive
// spheres of total power `light_power` (relative units; 0 = the lamp is off). For tests and the
// families.
void AddCatalogueModel(SynthScene& scene, const FurnitureCatalogue& catalogue, int entry,
                       const Eigen::Vector3d& base, double yaw_rad, uint16_t instance,
                       float light_power = 0.0f);

}  // namespace eyelevel
