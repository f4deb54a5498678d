#!/bin/sh
# Runs one libFuzzer target for a fixed time on a scratch copy of its seed
# corpus (the committed corpus is never modified). Fails (non-zero) on any
# finding; the crashing input is left in WORK/ as crash-*/leak-*/timeout-*.
# Usage: run_fuzzer.sh BINARY CORPUS_DIR WORK_DIR DEFAULT_SECONDS
# Env: FUZZ_SECONDS overrides the time per target; FUZZ_SEED (default 1) seeds
# libFuzzer's mutations, so one seed explores the same inputs every time (a
# finding replays); .ci/fuzz sets it from the commit under test, so each
# submission explores others. FUZZ_SEED=0 lets libFuzzer pick a random seed.
# LSAN_OPTIONS defaults to the suppressions of .ci/lsan.supp (third-party
# leaks), as in the sanitizer stage.
set -eu
LSAN_OPTIONS=${LSAN_OPTIONS:-suppressions=$(cd "$(dirname "$0")/.." && pwd)/.ci/lsan.supp:print_suppressions=0}
export LSAN_OPTIONS
bin=$1 corpus=$2 work=$3 seconds=${FUZZ_SECONDS:-$4}
rm -rf "$work"
mkdir -p "$work/corpus" "$work/tmp"
# The target's scratch files (fuzz_support.cpp) go below WORK: a process that
# dies on a finding cannot remove them itself, the next run's rm -rf does.
TMPDIR=$work/tmp
export TMPDIR
cp "$corpus"/* "$work/corpus/"
seeds=$(ls "$work/corpus" | wc -l)
echo "$(basename "$bin"): FUZZ_SEED=${FUZZ_SEED:-1}, $seconds s"
# -timeout: one input running 10 s is a hang; -rss_limit_mb: the limits of
# core/limits.h must keep every parser far below 2 GB.
set +e
"$bin" -seed="${FUZZ_SEED:-1}" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 \
  -artifact_prefix="$work/" "$work/corpus" >"$work/log.txt" 2>&1
rc=$?
set -e
grep -E '^stat::(number_of_executed_units|average_exec_per_sec|peak_rss_mb)' "$work/log.txt" || true
echo "seeds: $seeds, corpus after: $(ls "$work/corpus" | wc -l) files, $(du -sk "$work/corpus" | cut -f1) KiB"
if [ $rc -ne 0 ]; then
  tail -n 60 "$work/log.txt"
  echo "FINDING in $(basename "$bin"): see $work (exit $rc)"
fi
exit $rc
