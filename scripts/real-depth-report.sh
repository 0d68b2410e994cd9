#!/usr/bin/env bash
# Scores a depth-network weight file on the photoreal panoramas with true depth of
# shared/data/real-depth (validation only; see its SOURCES.md) with `eyelevel eval depth`: the
# network's own metric scale (no floor-fit scaling), raw and median-aligned (estimate x
# median(truth) / median(estimate); every pixel weighs the same), as a Markdown table.
#   mp3d_render     metric truth (float EXR, metres); its one invalid pixel (1e10) is left out by
#                   eval depth's --max-depth (1000 m by default).
#   realsee_render  relative truth (NAME_depth_relative.png, unknown units): only the
#                   median-aligned row is meaningful, its RMSE is in the file's units; the raw row
#                   is marked not meaningful.
# OUT_DIR (default: a new temporary folder) receives NAME_est_depth.exr (the estimates),
# report.json and report.md (the table, also printed). For the floor-fit scale error as well:
# eyelevel eval depth DATA --weights WEIGHTS --capture-height-m mp3d_render=1.30 -o OUT_DIR.
# Usage: scripts/real-depth-report.sh WEIGHTS [OUT_DIR]   (a few seconds on 2 cores)
# Environment: EYELEVEL (default build/src/eyelevel/tools/eyelevel), REAL_DEPTH_DATA (default
# ../shared/data/real-depth beside the repository).
set -euo pipefail
weights=${1:?usage: $0 WEIGHTS [OUT_DIR]}
repo=$(cd "$(dirname "$0")/.." && pwd)
eyelevel=${EYELEVEL:-$repo/build/src/eyelevel/tools/eyelevel}
data=${REAL_DEPTH_DATA:-$repo/../shared/data/real-depth}
out=${2:-$(mktemp -d "${TMPDIR:-/tmp}/real-depth-report.XXXXXX")}
[[ -f "$weights" ]] || { echo "$0: $weights: weight file does not exist" >&2; exit 1; }
[[ -x "$eyelevel" ]] || { echo "$0: $eyelevel: eyelevel binary not found (build it, or set EYELEVEL)" >&2; exit 1; }

"$eyelevel" -q eval depth "$data" --weights "$weights" -o "$out"
echo "(files in $out)" >&2
