#!/usr/bin/env bash
# Installs every Debian package EyeLevel needs to build, test and run, and the web viewer's npm
# packages (web/package-lock.json).
# Idempotent: packages already present are not touched, and `apt-get update`
# runs at most once per invocation (only when something is missing).
set -euo pipefail

packages=(
  build-essential
  cmake
  pkg-config
  clang-format
  clang               # clang++ 14: the fuzz targets (make fuzz, fuzz/)
  libclang-rt-14-dev  # libFuzzer + sanitizer runtimes of clang (a Recommends, so not pulled in)
  libopencv-dev       # image I/O (PNG/JPEG/WebP/TIFF/EXR/HDR), imgproc, photo
  libeigen3-dev
  libembree-dev       # ray tracing for the synthetic ground truth (synth/)
  libtbb-dev
  mypaint-data-extras # tileable photographic surface scans, used as synth textures
  sweethome3d-furniture # CC0 / CC-BY furniture catalogues (.sh3f: textured OBJ models) for synth
  blender-data        # CC0 world HDRIs (datafiles/studiolights/world) lighting the synth scenes
  libzip-dev          # reads the .sh3f catalogues (zip archives) (synth/catalogue)
  libtinyobjloader-dev # reads their OBJ/MTL models (synth/catalogue)
  libcli11-dev
  nlohmann-json3-dev
  libspdlog-dev
  libfmt-dev
  libgtest-dev
  libgmock-dev
  libbenchmark-dev
  libtorch-dev        # LibTorch 1.13 (CPU): the learned inpainter (nn/)
  libexiv2-dev        # exiv2 0.27: Photo Sphere XMP (GPano pose) of panoramas (depth/)
  libssl-dev          # OpenSSL 3 libcrypto: MD5 of the extended XMP of VR photo JPEGs (depth/vr_photo)
  libtinygltf-dev     # tinygltf 2.7: glTF 2.0 export of LDIs for the web / VR viewer (export/)
  chromium            # the real browser of the viewer's tests (headless, SwiftShader WebGL)
  libcpp-httplib-dev  # cpp-httplib 0.11: `eyelevel serve`, the viewer's local HTTP server (serve/)
  ffmpeg              # ffmpeg 5.1: its v360 filter is the oracle of the cubemap output tests
  libmeshoptimizer-dev  # meshoptimizer 0.18: EXT_meshopt_compression of the exported glb geometry (export/)
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "setup-deps: all ${#packages[@]} packages already installed"
else
  SUDO=""
  if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
  echo "setup-deps: installing ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -q
  $SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"
fi

# The web viewer (web/): its pinned npm packages, exactly as the committed lockfile says.
# playwright-core needs Node.js >= 20.
cd "$(dirname "$0")/../web"
if ! command -v node >/dev/null || ! command -v npm >/dev/null; then
  echo "setup-deps: Node.js >= 20 and npm are needed for the web viewer (web/)" >&2
  exit 1
fi
if [ "$(node -p 'process.versions.node.split(".")[0]')" -lt 20 ]; then
  echo "setup-deps: Node.js $(node --version) is too old for the web viewer; it needs >= 20" >&2
  exit 1
fi
if [ -d node_modules ] && [ node_modules/.package-lock.json -nt package-lock.json ]; then
  echo "setup-deps: web/node_modules is up to date"
else
  npm ci --no-audit --no-fund
fi
