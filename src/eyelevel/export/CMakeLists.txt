# meshoptimizer (Debian libmeshoptimizer-dev): the glb's EXT_meshopt_compression geometry.
find_package(meshoptimizer REQUIRED)
eyelevel_module(export
  SOURCES ldi_mesh.cc gltf_export.cc texture.cc
  DEPS eyelevel_ldi eyelevel_image nlohmann_json::nlohmann_json opencv_core opencv_imgcodecs
       opencv_imgproc meshoptimizer::meshoptimizer
  TESTS ldi_mesh_test.cc gltf_export_test.cc texture_test.cc
  TEST_DEPS eyelevel_render)
# tinygltf (Debian libtinygltf-dev, header-only): images are encoded by OpenCV and stored in the
# binary chunk, so its bundled stb image codecs are left out. Every file including tiny_gltf.h
# must see the same definitions.
target_compile_definitions(eyelevel_export PUBLIC TINYGLTF_NO_STB_IMAGE TINYGLTF_NO_STB_IMAGE_WRITE
                           TINYGLTF_NO_EXTERNAL_IMAGE
                           PRIVATE EYELEVEL_VERSION="${PROJECT_VERSION}")
