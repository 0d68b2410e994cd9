cmake_minimum_required(VERSION 3.25)
project(eyelevel VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

option(EYELEVEL_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(EYELEVEL_BUILD_TESTS "Build the GoogleTest suites" ON)
option(EYELEVEL_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)
option(EYELEVEL_FUZZ "Build the libFuzzer targets in fuzz/ (clang only; ASan + UBSan everywhere)" OFF)

# One interface target carries the warning flags (and sanitizers); every project target links it.
add_library(eyelevel_warnings INTERFACE)
target_compile_options(eyelevel_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow
                       -Wnon-virtual-dtor -Wold-style-cast -Wcast-align -Wunused -Woverloaded-virtual
                       -Wformat=2 -Werror)
# -O1 (ASan's recommended level) makes the instrumented suite's compute-bound tests 5-8x faster
# than -O0 with the same reports; -g1 (line tables only) keeps file:line in them and compiles
# about 30% faster than Debug's full -g. Both come after the build type's flags, so they win.
if(EYELEVEL_SANITIZE)
  target_compile_options(eyelevel_warnings INTERFACE -fsanitize=address,undefined
                         -fno-sanitize-recover=undefined -fno-omit-frame-pointer -O1 -g1)
  target_link_options(eyelevel_warnings INTERFACE -fsanitize=address,undefined)
endif()
# Fuzzing (fuzz/, `make fuzz`): every library gets libFuzzer's coverage instrumentation and
# ASan + UBSan; the fuzz targets add libFuzzer's main (-fsanitize=fuzzer) at their link.
if(EYELEVEL_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "EYELEVEL_FUZZ needs clang: configure with -DCMAKE_CXX_COMPILER=clang++")
  endif()
  target_compile_options(eyelevel_warnings INTERFACE -fsanitize=fuzzer-no-link,address,undefined
                         -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  target_link_options(eyelevel_warnings INTERFACE -fsanitize=address,undefined)
endif()

find_package(Threads REQUIRED)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs photo)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(spdlog REQUIRED)
find_package(fmt REQUIRED)
# LibTorch (nn/ only); found here so its imported targets are visible to every module linking nn.
find_package(Torch REQUIRED)

if(EYELEVEL_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
endif()
if(EYELEVEL_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
endif()

include(cmake/EyelevelModule.cmake)

# Modules in layering order (DESIGN.md): each folder only includes the ones above it.
foreach(module util geometry image metrics synth nn depth inpaint ldi render export serve pipeline
               tools)
  add_subdirectory(src/eyelevel/${module})
endforeach()
add_subdirectory(examples)
if(EYELEVEL_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
if(EYELEVEL_FUZZ)
  add_subdirectory(fuzz)
endif()
