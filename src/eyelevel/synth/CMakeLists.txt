find_package(embree 3 REQUIRED)
# libzip through pkg-config: its CMake package requires the zipcmp/zipmerge/ziptool programs.
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBZIP REQUIRED IMPORTED_TARGET libzip)
find_package(tinyobjloader REQUIRED)

# Furniture catalogues of Sweet Home 3D (.sh3f zip archives of OBJ models), read with libzip and
# tinyobjloader.
eyelevel_module(synth_catalogue
  SOURCES catalogue.cc
  DEPS eyelevel_image PkgConfig::LIBZIP tinyobjloader::tinyobjloader opencv_imgcodecs
  TESTS catalogue_test.cc)

# HDRI environment light: lookup and importance sampling.
eyelevel_module(synth_environment
  SOURCES environment.cc
  DEPS eyelevel_image
  TESTS environment_test.cc)

# What a real 360 camera does to the image: noise, vignetting, aberration, seams, JPEG, tripod.
eyelevel_module(synth_effects
  SOURCES camera_effects.cc
  DEPS eyelevel_image opencv_imgcodecs opencv_imgproc
  TESTS camera_effects_test.cc)

eyelevel_module(synth
  SOURCES analytic_room.cc textures.cc scene.cc tracer.cc path_tracer.cc families.cc
          home_families.cc dataset.cc
  DEPS eyelevel_image eyelevel_synth_catalogue eyelevel_synth_environment eyelevel_synth_effects
       embree nlohmann_json::nlohmann_json
  TESTS analytic_room_test.cc textures_test.cc tracer_test.cc path_tracer_test.cc
        home_families_test.cc)
