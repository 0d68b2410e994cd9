#!/usr/bin/env bash
# A long fuzzing session: every target (or the ones named) in turn for MINUTES minutes each,
# under ASan + UBSan, at the lowest CPU priority, one fuzzing process at a time. Meant to outlive
# the shell that starts it:
#   nohup setsid fuzz/long_run.sh [MINUTES per target (11)] [TARGET ...] >/dev/null 2>&1 &
# The targets are rebuilt (only them) in build-fuzz before each one, so fixes made in the meantime
# are fuzzed; configure build-fuzz once with `make fuzz`. A failed build (sources being edited)
# is noted and the binaries built before are used.
# libFuzzer runs in fork mode with one worker (-fork=1, the same load as -jobs=1) and keeps going
# after a crash, leak, timeout or out-of-memory (-ignore_crashes ...), so a finding that is
# already known does not end the session; each finding's input is kept.
# Outside the repository: logs in $FUZZ_LOGS/<target>.log (default /work/fuzz-logs), the growing
# corpus in $FUZZ_CORPUS/<target>/ (default /work/fuzz-corpus; the next session starts from it),
# findings in $FUZZ_LOGS/<target>-artifacts/, and the summary (runs, last cov:/ft: line, findings)
# in $FUZZ_LOGS/summary.txt, rewritten after every target.
set -uo pipefail
cd "$(dirname "$0")/.."
minutes=${1:-11}
shift $(( $# < 1 ? $# : 1 ))
build=${FUZZ_BUILD:-build-fuzz}
logs=${FUZZ_LOGS:-/work/fuzz-logs}
corpora=${FUZZ_CORPUS:-/work/fuzz-corpus}
summary="$logs/summary.txt"
list="$build/fuzz/fuzzers.txt"
mkdir -p "$logs" "$corpora"
if [ ! -f "$list" ]; then
  echo "long_run: $list is missing (run make fuzz once)" | tee "$summary" >&2
  exit 2
fi

{
  echo "# long fuzz run: $minutes min per target, started $(date -Is) at" \
    "$(git rev-parse --short HEAD) + working tree; ASan + UBSan, -fork=1, nice 19"
  echo "# target | runs | last status line | findings (inputs kept) | build"
} >"$summary"

# One line per kept input of a target's findings, counted: the uncaught exception or the
# sanitizer's summary, and the innermost EyeLevel function on the stack (replayed, since the
# fork-mode log holds no report).
describe_findings() {
  local exe=$1 artifacts=$2 f out what where scratch
  scratch=$(mktemp -d)  # Where a replay may write its own copy of the input.
  for f in "$artifacts"*; do
    [ -f "$f" ] || continue
    out=$(timeout 120 nice -n 19 "$exe" -rss_limit_mb=2048 -timeout=25 \
      -artifact_prefix="$scratch/" "$f" 2>&1)
    what=$(grep -m1 -A1 '^terminate called' <<<"$out" | tr -s '\n ' ' ')
    [ -n "$what" ] || what=$(grep -m1 -E 'runtime error:|internal error' <<<"$out")
    [ -n "$what" ] || what=$(grep -m1 '^SUMMARY: ' <<<"$out")
    [ -n "$what" ] || what="no report on replay (flaky, or a timeout / out-of-memory)"
    where=$(grep -m1 -oE ' in eyelevel::[^(]*' <<<"$out" | sed 's/^ in //')
    echo "${what% }, in ${where:-?}"
  done | sort | uniq -c | sed 's/^ */    /'
  rm -rf "$scratch"
}

# The target list is read once, before any rebuild.
mapfile -t entries < <(grep -v '^#' "$list")
for entry in "${entries[@]}"; do
  read -r name exe max_len dict seeds <<<"$entry"
  if [ $# -gt 0 ] && [[ " $* " != *" $name "* ]]; then continue; fi
  log="$logs/$name.log"
  artifacts="$logs/$name-artifacts/"
  mkdir -p "$corpora/$name" "$artifacts"

  built="built"
  if ! nice -n 19 cmake --build "$build" -j2 --target "eyelevel_fuzz_$name" \
      >"$logs/$name.build.log" 2>&1; then
    built="build failed ($logs/$name.build.log), older binary"
  fi
  if [ ! -x "$exe" ]; then
    echo "$name | - | not built | - | $built" >>"$summary"
    continue
  fi

  args=(-fork=1 -ignore_crashes=1 -ignore_timeouts=1 -ignore_ooms=1
        -max_total_time=$((minutes * 60)) -timeout=25 -rss_limit_mb=2048 -max_len="$max_len"
        -print_final_stats=1 -artifact_prefix="$artifacts")
  if [ "$dict" != "-" ]; then args+=(-dict="$dict"); fi
  echo "long_run: $name from $(date -Is): $exe ${args[*]} $corpora/$name $seeds" >"$log"
  touch "$logs/$name.started"
  (cd "$logs" && nice -n 19 "$exe" "${args[@]}" "$corpora/$name" "$seeds") >>"$log" 2>&1
  rc=$?
  # Scratch folders of fuzzing processes that crashed or were stopped (they skip the clean-up).
  find "${TMPDIR:-/tmp}" -maxdepth 1 -name "eyelevel-fuzz-$name-*" -newer "$logs/$name.started" \
    -exec rm -rf {} +
  echo "long_run: $name ended $(date -Is), rc $rc" >>"$log"

  last=$(grep -E '^#[0-9]+:? .*cov:' "$log" | tail -n 1)
  runs=$(sed -E 's/^#([0-9]+).*/\1/' <<<"$last")
  findings=$(find "$artifacts" -type f | wc -l)
  echo "$name | ${runs:-?} | ${last:-no status line} | $findings | $built" >>"$summary"
  if [ "$findings" -gt 0 ]; then describe_findings "$exe" "$artifacts" >>"$summary"; fi
done
echo "# finished $(date -Is)" >>"$summary"
