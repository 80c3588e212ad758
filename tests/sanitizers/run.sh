#!/usr/bin/env bash
# Runs ctest in a sanitizer build folder and fails on any sanitizer report.
#   tests/sanitizers/run.sh asan|tsan <build folder> [ctest arguments...]
# The options and suppression files of this folder apply to every process the
# tests start, the daemon children of the integration tests included. Each
# process writes its reports to <build>/sanitizer-logs/<kind>.<pid> instead of
# stderr: a report in a daemon child is found even when the test that started
# it passed (a daemon killed with SIGKILL at the end of a test never fails it).
set -euo pipefail
kind=$1
build=$2
shift 2
here=$(cd "$(dirname "$0")" && pwd)
logs=$(cd "$build" && pwd)/sanitizer-logs
rm -rf "$logs"
mkdir -p "$logs"

# Symbolised stacks in the reports (llvm-symbolizer comes with clang).
symbolizer=$(command -v llvm-symbolizer || command -v llvm-symbolizer-14 || true)
common="symbolize=1:print_summary=1${symbolizer:+:external_symbolizer_path=$symbolizer}"

case "$kind" in
  asan)
    # detect_leaks: LeakSanitizer runs at each normal process exit.
    # strict_string_checks / detect_stack_use_after_return: more than the defaults.
    export ASAN_OPTIONS="$common:log_path=$logs/asan:halt_on_error=1:detect_leaks=1:strict_string_checks=1:detect_stack_use_after_return=1:check_initialization_order=1:suppressions=$here/asan.supp"
    export LSAN_OPTIONS="suppressions=$here/lsan.supp:print_suppressions=0"
    export UBSAN_OPTIONS="$common:log_path=$logs/ubsan:halt_on_error=1:print_stacktrace=1:suppressions=$here/ubsan.supp"
    ;;
  tsan)
    # halt_on_error: a race ends the process at once, so the test sees it.
    # second_deadlock_stack: both stacks of a lock-order inversion.
    export TSAN_OPTIONS="$common:log_path=$logs/tsan:halt_on_error=1:second_deadlock_stack=1:suppressions=$here/tsan.supp"
    ;;
  *)
    echo "usage: $0 asan|tsan <build folder> [ctest arguments...]" >&2
    exit 2
    ;;
esac

rc=0
(cd "$build" && ctest --output-on-failure "$@") || rc=$?

reports=$(find "$logs" -type f | sort)
if [ -n "$reports" ]; then
  for f in $reports; do
    echo "==== $f"
    cat "$f"
  done
  echo "sanitizers: $(echo "$reports" | wc -l) report(s) in $logs" >&2
  exit 1
fi
if [ "$rc" -ne 0 ]; then
  echo "sanitizers: ctest failed (rc $rc), no sanitizer report" >&2
  exit "$rc"
fi
echo "sanitizers ($kind): clean"
