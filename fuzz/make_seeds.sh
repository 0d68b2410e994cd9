#!/usr/bin/env bash
# Regenerates the committed seed corpora fuzz/corpus/<target>/ from the shipped examples with
# make_seeds.cc (deterministic), built in the fuzz build folder (configured by `make fuzz`).
#   fuzz/make_seeds.sh [BUILD (build-fuzz)]
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build-fuzz}
if [ ! -f "$build/CMakeCache.txt" ]; then
  cmake -S . -B "$build" -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DEYELEVEL_FUZZ=ON -DEYELEVEL_BUILD_TESTS=OFF -DEYELEVEL_BUILD_BENCHMARKS=OFF
fi
cmake --build "$build" -j"${JOBS:-2}" --target eyelevel_fuzz_make_seeds
rm -rf fuzz/corpus
"$build/fuzz/eyelevel_fuzz_make_seeds" . fuzz/corpus
echo "make_seeds: $(find fuzz/corpus -type f | wc -l) seeds, $(du -sh fuzz/corpus | cut -f1);" \
  "largest: $(find fuzz/corpus -type f -printf '%s %p\n' | sort -n | tail -n 1)"
