#!/usr/bin/env bash
# Runs every fuzz target of a built fuzz folder (`make fuzz`) for a fixed time each, one after
# the other, and fails if any of them finds a crash, a leak, a hang (-timeout), a sanitizer report
# or an out-of-memory. The committed seeds (fuzz/corpus/<target>) and the saved reproducers of
# earlier findings (fuzz/regressions/<target>, all replayed first) are only read; what a run adds
# goes to BUILD/fuzz-corpus/<target>, logs to BUILD/fuzz-logs/<target>.log, and a finding's input
# to BUILD/fuzz-artifacts/<target>/.
#   fuzz/run.sh [BUILD (build-fuzz)] [SECONDS per target (20)] [TARGET ...]
set -uo pipefail
cd "$(dirname "$0")/.."
build=${1:-build-fuzz}
seconds=${2:-20}
shift $(( $# < 2 ? $# : 2 ))
list="$build/fuzz/fuzzers.txt"
if [ ! -f "$list" ]; then
  echo "fuzz: $list is missing (configure with -DEYELEVEL_FUZZ=ON first: make fuzz)" >&2
  exit 2
fi

failed=()
ran=0
while read -r name exe max_len dict seeds; do
  case "$name" in "#"* | "") continue ;; esac
  if [ $# -gt 0 ] && [[ " $* " != *" $name "* ]]; then continue; fi
  corpus="$build/fuzz-corpus/$name"
  artifacts="$build/fuzz-artifacts/$name/"
  log="$build/fuzz-logs/$name.log"
  mkdir -p "$corpus" "$artifacts" "$(dirname "$log")"
  dirs=("$corpus" "$seeds")
  if [ -d "fuzz/regressions/$name" ]; then dirs+=("fuzz/regressions/$name"); fi
  args=(-max_total_time="$seconds" -timeout=25 -rss_limit_mb=2048 -max_len="$max_len"
        -print_final_stats=1 -artifact_prefix="$artifacts")
  if [ "$dict" != "-" ]; then args+=(-dict="$dict"); fi
  start=$(date +%s)
  "$exe" "${args[@]}" "${dirs[@]}" >"$log" 2>&1
  rc=$?
  ran=$((ran + 1))
  stats=$(grep -E '^#[0-9]+' "$log" | tail -n 1)
  execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log")
  echo "fuzz: $name: ${execs:-?} runs in $(( $(date +%s) - start )) s, ${stats:-no stats} (rc $rc)"
  if [ $rc -ne 0 ]; then
    failed+=("$name")
    echo "fuzz: $name FAILED; the report (full log: $log):" >&2
    grep -E -A 25 \
      '^==[0-9]+==ERROR|runtime error|^SUMMARY|deadly signal|terminate called|internal error' \
      "$log" | head -n 60 >&2
    ls "$artifacts" >&2
  fi
done <"$list"

if [ $ran -eq 0 ]; then
  echo "fuzz: no target matched" >&2
  exit 2
fi
if [ ${#failed[@]} -gt 0 ]; then
  echo "fuzz: findings in ${failed[*]} (inputs under $build/fuzz-artifacts/)" >&2
  exit 1
fi
echo "fuzz: $ran targets, no findings"
