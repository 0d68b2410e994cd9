// The DESIGN.md semantic classes that the synthetic scenes write (labels.png), by name.
#pragma once

#include <cstdint>

namespace eyelevel::synth_labels {

enum Label : uint8_t {
  kFloor = 1,
  kCeiling = 2,
  kWall = 3,
  kSky = 4,
  kFurniture = 5,
  kObject = 6,
  kVegetation = 7,
  kPerson = 8,
  kVehicle = 9,
  kStructure = 10,
};

}  // namespace eyelevel::synth_labels
