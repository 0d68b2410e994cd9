# libFuzzer targets (EYELEVEL_FUZZ=ON, clang only; see fuzz/README.md). The top-level
# EYELEVEL_FUZZ block instruments every library through eyelevel_warnings
# (-fsanitize=fuzzer-no-link,address,undefined); each target here links libFuzzer's main.
# `make fuzz` builds them all through the target eyelevel_fuzzers (never `all`: that would compile
# LibTorch code with clang) and runs each one briefly with fuzz/run.sh.

find_package(PkgConfig REQUIRED)
# exiv2 0.27 as in src/eyelevel/depth (an IMPORTED target, so its headers are system headers).
pkg_check_modules(EXIV2 REQUIRED IMPORTED_TARGET exiv2)

add_custom_target(eyelevel_fuzzers)
# fuzzers.txt: one line per target; $<TARGET_FILE:...> in it is resolved at generation time.
set(EYELEVEL_FUZZERS_LIST ${CMAKE_CURRENT_BINARY_DIR}/fuzzers.txt.in)
file(WRITE ${EYELEVEL_FUZZERS_LIST}
     "# name executable max_len dictionary seed_corpus (written by fuzz/CMakeLists.txt)\n")

# eyelevel_fuzzer(NAME [DICT D] MAX_LEN <bytes> [SOURCES ...] DEPS ...)
# Declares the executable eyelevel_fuzz_<NAME> from <NAME>_fuzzer.cc (plus SOURCES), seeded from
# fuzz/corpus/<NAME>/ with the dictionary fuzz/dict/D.dict, inputs of at most MAX_LEN bytes, and
# lists it in fuzzers.txt, which fuzz/run.sh and fuzz/long_run.sh read.
function(eyelevel_fuzzer name)
  cmake_parse_arguments(ARG "" "DICT;MAX_LEN" "SOURCES;DEPS" ${ARGN})
  set(target eyelevel_fuzz_${name})
  add_executable(${target} ${name}_fuzzer.cc ${ARG_SOURCES})
  target_include_directories(${target} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}
                             ${PROJECT_SOURCE_DIR}/src)
  target_link_libraries(${target} PRIVATE ${ARG_DEPS} eyelevel_warnings)
  target_link_options(${target} PRIVATE -fsanitize=fuzzer)
  add_dependencies(eyelevel_fuzzers ${target})
  set(dict -)
  if(ARG_DICT)
    set(dict ${CMAKE_CURRENT_SOURCE_DIR}/dict/${ARG_DICT}.dict)
  endif()
  file(APPEND ${EYELEVEL_FUZZERS_LIST} "${name} $<TARGET_FILE:${target}> ${ARG_MAX_LEN} ${dict} "
       "${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name}\n")
endfunction()

# The LDI reader and writer alone (ldi.cc, ldi_io.cc): eyelevel_ldi would also compile the builder,
# the discontinuity detection and eyelevel_inpaint, about a quarter of the fuzz build's time, for
# code the LDI targets never call. Link eyelevel_ldi instead if ldi_io.cc starts to need more.
add_library(eyelevel_fuzz_ldi_io STATIC ${PROJECT_SOURCE_DIR}/src/eyelevel/ldi/ldi.cc
                                        ${PROJECT_SOURCE_DIR}/src/eyelevel/ldi/ldi_io.cc)
target_include_directories(eyelevel_fuzz_ldi_io PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(eyelevel_fuzz_ldi_io PUBLIC eyelevel_image nlohmann_json::nlohmann_json
                      opencv_core opencv_imgcodecs PRIVATE eyelevel_warnings)

# One line per target.
eyelevel_fuzzer(image DICT image MAX_LEN 16384 DEPS eyelevel_image)
eyelevel_fuzzer(depth DICT image MAX_LEN 16384 DEPS eyelevel_image)
eyelevel_fuzzer(labels DICT image MAX_LEN 8192 DEPS eyelevel_image)
eyelevel_fuzzer(ldi_manifest DICT ldi_manifest MAX_LEN 4096 DEPS eyelevel_fuzz_ldi_io)
eyelevel_fuzzer(ldi_layer DICT image MAX_LEN 8192 DEPS eyelevel_fuzz_ldi_io)
eyelevel_fuzzer(http DICT http MAX_LEN 4096 DEPS eyelevel_serve opencv_core)
# eyelevel_depth links LibTorch (nn/): the pose reader's two torch-free sources are compiled here.
eyelevel_fuzzer(xmp DICT xmp MAX_LEN 8192
  SOURCES ${PROJECT_SOURCE_DIR}/src/eyelevel/depth/pano_pose.cc
          ${PROJECT_SOURCE_DIR}/src/eyelevel/depth/level.cc
  DEPS eyelevel_image PkgConfig::EXIV2 fmt::fmt Eigen3::Eigen)

file(GENERATE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/fuzzers.txt INPUT ${EYELEVEL_FUZZERS_LIST})

# Writes the committed seed corpora (fuzz/make_seeds.sh); not a fuzzer, not part of `make fuzz`.
add_executable(eyelevel_fuzz_make_seeds make_seeds.cc)
target_include_directories(eyelevel_fuzz_make_seeds PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(eyelevel_fuzz_make_seeds PRIVATE eyelevel_fuzz_ldi_io PkgConfig::EXIV2
                      eyelevel_warnings)
