#!/usr/bin/env bash
# Runs the libFuzzer harnesses of a -DVERBD_FUZZ=ON build (make fuzz).
#   tests/fuzz/run_fuzz.sh BUILD_DIR [SECONDS] [HARNESS...]
# SECONDS per harness (default 600); no HARNESS: all of them. FUZZ_JOBS (default
# 1) harnesses run at once, each under `nice -n 19`. Each grows its own corpus
# in BUILD_DIR/fuzz-corpus/<name> (the seeds in tests/fuzz/corpus/<name> are
# read, never written), logs to BUILD_DIR/fuzz-logs/<name>.log and leaves any
# crash, leak, OOM or timeout input in BUILD_DIR/artifacts/<name>/. Prints one
# line per harness (seconds, execs, corpus size, peak RSS, result) and writes
# them to BUILD_DIR/fuzz-summary.txt. Fails when any harness found something.
set -uo pipefail
build="${1:?usage: run_fuzz.sh BUILD_DIR [SECONDS] [HARNESS...]}"
seconds="${2:-600}"
shift $(( $# >= 2 ? 2 : 1 ))
here="$(cd "$(dirname "$0")" && pwd)"
jobs="${FUZZ_JOBS:-1}"
rss="${FUZZ_RSS_MB:-2048}"

# The longest input each harness is given: a few request or file sizes, well
# above its seeds. Work that grows with the body beyond these is the routes'
# work limits' business (--max-* flags), not the parsers'.
declare -A max_len=(
  [lisp]=16384 [states]=16384 [fluents]=16384 [tracks]=16384 [ndjson]=16384
  [scenario_yaml]=16384 [scenario_json]=16384 [signature_json]=16384 [vfsm_json]=16384
  [ml_model_json]=8192 [api_keys]=4096 [http]=16384)
declare -A dict=(
  [lisp]=lisp [states]=json [fluents]=json [tracks]=json [ndjson]=json [scenario_yaml]=yaml
  [scenario_json]=json [signature_json]=json [vfsm_json]=json [ml_model_json]=json [api_keys]=keys [http]=http)

harnesses=("$@")
[ ${#harnesses[@]} -eq 0 ] && harnesses=(lisp states fluents tracks ndjson scenario_yaml scenario_json
                                         signature_json vfsm_json ml_model_json api_keys http)
mkdir -p "$build/fuzz-logs" "$build/fuzz-corpus" "$build/artifacts"

run_one() {
  local h="$1" bin="$build/tests/fuzz/${1}_fuzz"
  local corpus="$build/fuzz-corpus/$h" art="$build/artifacts/$h/" log="$build/fuzz-logs/$h.log"
  mkdir -p "$corpus" "$art"
  if [ ! -x "$bin" ]; then echo "$h: no binary $bin (build the fuzzers target first)" > "$log"; return 1; fi
  local start=$SECONDS marker="$build/fuzz-logs/$h.started"
  : > "$marker"  # this run's artifacts are the files newer than it, not those an earlier run left
  nice -n 19 "$bin" -max_total_time="$seconds" -rss_limit_mb="$rss" -timeout=10 -max_len="${max_len[$h]:-16384}" \
    -dict="$here/dict/${dict[$h]:-json}.dict" -artifact_prefix="$art" -print_final_stats=1 \
    "$corpus" "$here/corpus/$h" > "$log" 2>&1
  local rc=$?
  local took=$(( SECONDS - start ))
  local execs peak files found
  execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -n 1)
  peak=$(sed -n 's/^stat::peak_rss_mb: *//p' "$log" | tail -n 1)
  files=$(find "$corpus" -type f | wc -l)
  found=$(find "$art" -type f -newer "$marker" | wc -l)
  local result="ok"
  if [ "$rc" -ne 0 ] || [ "$found" -ne 0 ]; then
    result="FAILED (exit $rc, $found artifact(s): $(grep -m1 -o 'ERROR: [A-Za-z]*Sanitizer: [a-z-]*\|ERROR: libFuzzer: [a-z-]*\|runtime error: .*' "$log" | head -c 160))"
  fi
  printf '%-15s %6ss %12s execs %6s corpus files %6s MB peak RSS  %s\n' "$h" "$took" "${execs:-?}" "$files" \
    "${peak:-?}" "$result" | tee "$build/fuzz-logs/$h.summary"
  [ "$result" = "ok" ]
}

failed=0
running=0
for h in "${harnesses[@]}"; do
  if [ "$running" -ge "$jobs" ]; then wait -n || failed=1; running=$((running - 1)); fi
  run_one "$h" &
  running=$((running + 1))
done
while [ "$running" -gt 0 ]; do wait -n || failed=1; running=$((running - 1)); done
for h in "${harnesses[@]}"; do cat "$build/fuzz-logs/$h.summary" 2>/dev/null; done > "$build/fuzz-summary.txt"
echo "summary: $build/fuzz-summary.txt; logs: $build/fuzz-logs/; crash inputs: $build/artifacts/"
exit "$failed"
