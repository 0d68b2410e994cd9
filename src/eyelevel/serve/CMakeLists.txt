# Serve: the static HTTP server of `eyelevel serve` (web/VR viewer at /, exported scenes under
# /scenes/). Debian's cpp-httplib 0.11.4 is a header plus a shared library built with OpenSSL,
# zlib and Brotli support; its pkg-config file carries the matching CPPHTTPLIB_* definitions,
# which must agree with the library's build (they change the classes' layout).
find_package(PkgConfig REQUIRED)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)

eyelevel_module(serve
  SOURCES static_server.cc
  DEPS eyelevel_util PkgConfig::HTTPLIB nlohmann_json::nlohmann_json
  TESTS static_server_test.cc)
# FindViewerDir falls back to the source tree's web/dist.
target_compile_definitions(eyelevel_serve PRIVATE EYELEVEL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
