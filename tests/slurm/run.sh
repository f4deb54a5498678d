#!/bin/sh
# Slurm integration test (CTest label "slurm"): a real single-node Slurm on
# localhost runs a small dataset as 4 shards plus the merge job, and the merged
# dataset must be byte-identical to a single-process run. Then a shard is
# requeued while it runs (--requeue), and another is killed mid-run and
# `projmark farm resume` resubmits it; both must again give identical bytes.
# Merge must refuse a set with a missing or a corrupted shard. Last, a tiny
# experiment (tests/slurm/experiment.json) runs as Slurm jobs
# (`projmark experiment --farm slurm --shards 2`) and must give the same report, tables
# and plots, byte for byte, as the same experiment run locally, after its
# train job was cancelled and the resubmission sent only train, eval and the
# report again. The Slurm
# daemons the test starts are stopped on exit.
#
# usage: sh tests/slurm/run.sh PROJMARK_BINARY [SPEC.json]
# env:   SLURM_TEST_KEEP=1 keeps the work directory; SLURM_TEST_NO_INSTALL=1
#        skips the apt-get step; SLURM_TEST_TIMEOUT (s, default 840) bounds it.
set -eu

here=$(cd "$(dirname "$0")" && pwd)
PROJMARK=${1:?usage: run.sh PROJMARK_BINARY [SPEC.json]}
SPEC=${2:-$here/dataset.json}
PROJMARK=$(cd "$(dirname "$PROJMARK")" && pwd)/$(basename "$PROJMARK")
TIMEOUT=${SLURM_TEST_TIMEOUT:-840}
T0=$(date +%s)

say() { printf '[slurm-test %4ds] %s\n' "$(($(date +%s) - T0))" "$*"; }
die() {
  say "FAIL: $*"
  exit 1
}

if [ "${SLURM_TEST_NO_INSTALL:-0}" != 1 ]; then sh "$here/install.sh"; fi

WORK=$(mktemp -d "${TMPDIR:-/tmp}/projmark-slurm.XXXXXX")
chmod 755 "$WORK"
SLURM_TEST_DIR=$WORK/slurm
mkdir -p "$SLURM_TEST_DIR"
. "$here/slurm_env.sh"

watchdog_pid=""
cleanup() {
  status=$?
  [ -z "$watchdog_pid" ] || kill "$watchdog_pid" 2>/dev/null || true
  slurm_stop || true
  if [ "${SLURM_TEST_KEEP:-0}" = 1 ] || [ "$status" -ne 0 ]; then
    say "work directory kept: $WORK"
  else
    rm -rf "$WORK"
  fi
  exit "$status"
}
trap cleanup EXIT
trap 'exit 130' INT TERM
# The whole test is bounded: the watchdog interrupts the script, whose EXIT
# trap then stops the daemons.
# Its sleep must not hold the test's stdout/stderr: ctest waits for the pipe
# to close, so a stray sleep would keep a finished test running for TIMEOUT.
(
  trap 'kill "$sleeper" 2>/dev/null; exit 0' TERM
  sleep "$TIMEOUT" </dev/null >/dev/null 2>&1 &
  sleeper=$!
  wait "$sleeper" && echo "[slurm-test] timeout after ${TIMEOUT}s" >&2 && kill -TERM $$
) &
watchdog_pid=$!

say "starting a private Slurm in $SLURM_TEST_DIR"
slurm_start || die "Slurm did not start"
sinfo

# Waits until none of the given job ids is pending or running (one row per
# array task); fails after $2 seconds.
wait_jobs() {
  ids=$1
  limit=$2
  w=0
  while [ "$w" -lt "$limit" ]; do
    live=$(squeue --noheader --array --jobs="$ids" --states=PENDING,RUNNING,CONFIGURING,COMPLETING,REQUEUED,SUSPENDED \
      --format='%i %T %r' 2>/dev/null || true)
    [ -n "$live" ] || return 0
    sleep 1
    w=$((w + 1))
  done
  squeue --array --jobs="$ids" --states=all >&2 || true
  die "jobs $ids still active after ${limit}s"
}

# State word of one job or array task ("12" or "12_3") while Slurm remembers it.
job_state() { squeue --noheader --array --states=all --jobs="${1%%_*}" --format='%i %T' 2>/dev/null | awk -v id="$1" '$1 == id {print $2}'; }

job_id_of() { # $1 = dataset dir, $2 = kind (shards|merge): the latest such job id
  awk -v want="\"$2\"" '
    /"kind":/ {kind = $2; sub(/,$/, "", kind)}
    /"job_id":/ && kind == want {id = $2; gsub(/[",]/, "", id)}
    END {print id}' "$1/farm/jobs.json"
}

# Every file of the reference dataset, and no other, with the same bytes
# (DIR/farm holds only the farm's scripts, logs and job record).
compare_datasets() {
  ref=$1
  got=$2
  (cd "$ref" && find . -type f ! -path './farm/*' | LC_ALL=C sort) >"$WORK/ref.files"
  (cd "$got" && find . -type f ! -path './farm/*' | LC_ALL=C sort) >"$WORK/got.files"
  if ! cmp -s "$WORK/ref.files" "$WORK/got.files"; then
    diff "$WORK/ref.files" "$WORK/got.files" | head -20 >&2 || true
    die "$got does not hold the same files as the single-process run"
  fi
  n=0
  while IFS= read -r f; do
    cmp -s "$ref/$f" "$got/$f" || die "$got/$f differs from the single-process run"
    n=$((n + 1))
  done <"$WORK/ref.files"
  [ -f "$got/manifest.json" ] || die "$got has no manifest.json"
  say "identical to the single-process run: $n files, manifest.json included"
}

print_shard_times() {
  for log in "$1"/farm/logs/shard-*.out; do
    [ -f "$log" ] || continue
    awk -v f="$(basename "$log")" '
      /projmark-farm: shard .* start/ {s = $5; tag = $3; rc = $9}
      /projmark-farm: shard .* end/ {e = $5}
      END {
        if (s != "" && e != "") printf "  %-28s shard %s  %3d s  (restart %s)\n", f, tag, e - s, rc;
        else if (s != "") printf "  %-28s shard %s  did not finish (restart %s)\n", f, tag, rc;
      }' "$log"
  done
}

# 1. The single-process reference.
say "single-process reference run: projmark generate $(basename "$SPEC")"
t=$(date +%s)
"$PROJMARK" generate "$SPEC" -o "$WORK/ref" --threads 2 >"$WORK/ref.log" 2>&1 ||
  { cat "$WORK/ref.log"; die "single-process generate failed"; }
say "reference done in $(($(date +%s) - t)) s"

# 2. Four shards and the merge job.
say "farm submit --shards 4"
"$PROJMARK" farm submit "$SPEC" -o "$WORK/farm4" --shards 4 --cpus 1 --time 00:10:00 ||
  die "farm submit failed"
shard_job=$(job_id_of "$WORK/farm4" shards)
merge_job=$(job_id_of "$WORK/farm4" merge)
t=$(date +%s)
wait_jobs "$shard_job,$merge_job" 300
say "4 shards + merge finished in $(($(date +%s) - t)) s; shard wall times:"
print_shard_times "$WORK/farm4"
[ "$(job_state "$merge_job")" = COMPLETED ] ||
  { cat "$WORK"/farm4/farm/logs/merge-*.out >&2 || true; die "merge job $merge_job: $(job_state "$merge_job")"; }
"$PROJMARK" farm status "$WORK/farm4"
compare_datasets "$WORK/ref" "$WORK/farm4"

# 3. Merge refuses a corrupted shard file and a missing one (on copies).
say "merge must refuse a corrupted and a missing shard file"
# A shard's own file (a positive crop listed in an item record), not an
# aggregate that the merge rewrites.
victim=$(cd "$WORK/farm4" && find ./train/pos -name '*.png' | LC_ALL=C sort | head -n 1)
[ -n "$victim" ] || die "no PNG in the dataset to corrupt"
for mode in corrupt missing; do
  cp -a "$WORK/farm4" "$WORK/broken-$mode"
  if [ "$mode" = corrupt ]; then
    printf 'X' | dd of="$WORK/broken-$mode/$victim" bs=1 seek=100 conv=notrunc 2>/dev/null
  else
    rm "$WORK/broken-$mode/$victim"
  fi
  set +e
  "$PROJMARK" farm merge "$WORK/broken-$mode" --spec "$SPEC" --shards 4 >"$WORK/merge-$mode.log" 2>&1
  rc=$?
  set -e
  cat "$WORK/merge-$mode.log"
  [ "$rc" -eq 2 ] || die "merge of a $mode shard file exited $rc, expected 2"
  grep -q "$(basename "$victim")" "$WORK/merge-$mode.log" ||
    die "merge message does not name the $mode file $victim"
  grep -q "shard [0-9]/4" "$WORK/merge-$mode.log" || die "merge message does not name the shard"
done

# The interrupted runs pause for 8 s after each shard's first item
# (PROJMARK_PAUSE_AFTER_ITEMS, passed on by sbatch's default --export=ALL),
# so the requeue and the kill land mid-run: without it a shard of 3 small
# items could finish between the poll that saw it running and the signal,
# and the merge of a "killed" set then rightly succeeded (a CI failure).
# farm resume runs without it.
PAUSE=1:8

# Waits until task $1 runs and its dataset has at least one finished item
# record newer than the submission, so that the interruption is mid-run.
wait_running() {
  task=$1
  dir=$2
  limit=$3
  t=0
  while [ "$t" -lt "$limit" ]; do
    if [ "$(job_state "$task")" = RUNNING ]; then
      shard=${task##*_}
      done_items=$("$PROJMARK" farm status "$dir" 2>/dev/null | awk -v s="shard $shard/4:" 'index($0, s) == 1 {print $4}')
      case "$done_items" in
        "("0/*|"") ;;
        *) say "task $task is running with $done_items items"; return 0 ;;
      esac
    fi
    sleep 0.5
    t=$((t + 1))
  done
  die "task $task did not get going within $((limit / 2)) s"
}

# 4. --requeue: Slurm requeues a running shard; its rerun ends in the same bytes.
say "farm submit --requeue, then scontrol requeue of a running shard"
PROJMARK_PAUSE_AFTER_ITEMS=$PAUSE "$PROJMARK" farm submit "$SPEC" -o "$WORK/requeue" --shards 4 --cpus 1 --requeue ||
  die "submit failed"
shard_job=$(job_id_of "$WORK/requeue" shards)
merge_job=$(job_id_of "$WORK/requeue" merge)
wait_running "${shard_job}_0" "$WORK/requeue" 600
scontrol requeue "${shard_job}_0" || die "scontrol requeue ${shard_job}_0 failed"
say "requeued ${shard_job}_0"
wait_jobs "$shard_job,$merge_job" 400
print_shard_times "$WORK/requeue"
grep -q "restart 1" "$WORK"/requeue/farm/logs/shard-"${shard_job}"_0.out ||
  die "task ${shard_job}_0 did not run a second time"
[ "$(job_state "$merge_job")" = COMPLETED ] || die "merge job $merge_job: $(job_state "$merge_job")"
compare_datasets "$WORK/ref" "$WORK/requeue"

# 5. Kill a shard mid-run; the merge must not run; farm resume finishes it.
say "farm submit, then scancel of a running shard, then farm resume"
PROJMARK_PAUSE_AFTER_ITEMS=$PAUSE "$PROJMARK" farm submit "$SPEC" -o "$WORK/killed" --shards 4 --cpus 1 ||
  die "submit failed"
shard_job=$(job_id_of "$WORK/killed" shards)
merge_job=$(job_id_of "$WORK/killed" merge)
wait_running "${shard_job}_1" "$WORK/killed" 600
# SIGKILL of the generator process, as a crash or an OOM kill would do it,
# leaving whatever it had half-written; scancel if it cannot be found.
gen_pid=$(pgrep -f -- "generate .* -o $WORK/killed --shard 1/4" | head -n 1 || true)
if [ -n "$gen_pid" ]; then
  kill -KILL "$gen_pid"
  say "killed the generate process $gen_pid of ${shard_job}_1 mid-run"
else
  scancel "${shard_job}_1"
  say "cancelled ${shard_job}_1 mid-run"
fi
wait_jobs "$shard_job,$merge_job" 400
"$PROJMARK" farm status "$WORK/killed"
[ ! -f "$WORK/killed/manifest.json" ] || die "a manifest was written although shard 1 was killed"
set +e
"$PROJMARK" farm merge "$WORK/killed" >"$WORK/merge-killed.log" 2>&1
rc=$?
set -e
cat "$WORK/merge-killed.log"
[ "$rc" -eq 2 ] || die "merge of a set with a killed shard exited $rc, expected 2"
grep -q "shard 1/4" "$WORK/merge-killed.log" || die "merge message does not name shard 1/4"
"$PROJMARK" farm resume "$WORK/killed" || die "farm resume failed"
shard_job2=$(job_id_of "$WORK/killed" shards)
merge_job2=$(job_id_of "$WORK/killed" merge)
[ "$shard_job2" != "$shard_job" ] || die "resume submitted no shard job"
t=$(date +%s)
wait_jobs "$shard_job2,$merge_job2" 300
say "resumed shard + merge finished in $(($(date +%s) - t)) s"
print_shard_times "$WORK/killed"
[ "$(job_state "$merge_job2")" = COMPLETED ] || die "merge job $merge_job2: $(job_state "$merge_job2")"
"$PROJMARK" farm status "$WORK/killed"
compare_datasets "$WORK/ref" "$WORK/killed"
"$PROJMARK" farm resume "$WORK/killed" | grep -q "nothing to resume" || die "a second resume found work"

# 6. An experiment as Slurm jobs: one job per step (generate steps of several
# items as a shard array plus the step job, which merges), afterok on the
# steps it needs, a report job; the same report bytes as a local run (which
# runs meanwhile, on the CPUs the jobs leave).
EXP_SPEC=$here/experiment.json
EXP=$WORK/exp-slurm
# Every job id of an experiment's record, comma-separated.
exp_job_ids() { awk '/"job_id":/ {id = $2; gsub(/[",]/, "", id); ids = ids (ids ? "," : "") id} END {print ids}' "$1/slurm/jobs.json"; }
# report.md, timings.md aside (wall times), every table and plot.
compare_reports() {
  for f in report.md $(cd "$1" && find tables plots -type f | LC_ALL=C sort); do
    [ -f "$2/$f" ] || die "$2/$f is missing (the local run has it)"
    cmp -s "$1/$f" "$2/$f" || { diff "$1/$f" "$2/$f" | head -20 >&2 || true; die "$2/$f differs from the local run"; }
  done
  [ "$(cd "$1" && find tables plots -type f | wc -l)" = "$(cd "$2" && find tables plots -type f | wc -l)" ] ||
    die "$2 has other tables or plots than the local run"
  say "report.md and $(cd "$1" && find tables plots -type f | wc -l) table and plot files identical to the local run"
}
# The job id of step $2 in experiment $1's record (its latest step job).
exp_step_job() {
  awk -v want="\"$2\"," '$1 == "\"step\":" {s = $2} $1 == "\"job_id\":" && s == want {id = $2; gsub(/[",]/, "", id)}
    END {print id}' "$1/slurm/jobs.json"
}
say "experiment --farm slurm $(basename "$EXP_SPEC"), its train job cancelled; the same experiment locally"
t=$(date +%s)
"$PROJMARK" experiment "$EXP_SPEC" -o "$EXP" --farm slurm --cpus 1 --mem 1G --time 00:10:00 --shards 2 ||
  die "experiment --farm slurm failed"
ids=$(exp_job_ids "$EXP")
# 5 step jobs, a report job, and 2-task shard arrays for the negatives and the
# training set (the test set is a single frame: one item, no array).
[ "$(echo "$ids" | tr ',' '\n' | wc -l)" -eq 8 ] || die "expected 8 jobs, got $ids"
# A failure: the train job, still waiting for its training data, is
# cancelled; the eval and report jobs after it must be cancelled by Slurm
# (--kill-on-invalid-dep), the generate steps must finish.
train_job=$(exp_step_job "$EXP" train_square_full)
scancel "$train_job" || die "scancel $train_job failed"
"$PROJMARK" experiment "$EXP_SPEC" -o "$WORK/exp-local" --threads 1 >"$WORK/exp-local.log" 2>&1 ||
  { cat "$WORK/exp-local.log"; die "local experiment failed"; }
wait_jobs "$ids" 300
say "experiment jobs ended $(($(date +%s) - t)) s after the submission"
"$PROJMARK" experiment --status "$EXP" | tee "$WORK/exp-status.log"
grep -q "5 steps and the report: 3 done, 0 submitted, 3 failed, 0 pending" "$WORK/exp-status.log" ||
  { cat "$EXP"/slurm/logs/*.out >&2 || true; die "expected the 3 generate steps done, train, eval and report failed"; }
grep -q "train_square_full .* failed (job $train_job, CANCELLED" "$WORK/exp-status.log" ||
  die "status does not show the cancelled train job $train_job"

# Resubmission after the failure submits only what is not finished.
"$PROJMARK" experiment "$EXP_SPEC" -o "$EXP" --farm slurm --cpus 1 --mem 1G --time 00:10:00 --shards 2 |
  tee "$WORK/exp-resubmit.log"
grep -q "5 steps: 3 complete, 0 still queued or running, 3 jobs submitted" "$WORK/exp-resubmit.log" ||
  die "the resubmission did not submit exactly train, eval and the report"
t=$(date +%s)
wait_jobs "$(exp_job_ids "$EXP")" 120
say "resubmitted train + eval + report finished in $(($(date +%s) - t)) s"
"$PROJMARK" experiment --status "$EXP" | tee "$WORK/exp-status2.log"
grep -q "5 steps and the report: 6 done, 0 submitted, 0 failed, 0 pending" "$WORK/exp-status2.log" ||
  { cat "$EXP"/slurm/logs/*.out >&2 || true; die "the resubmitted jobs did not finish the experiment"; }
compare_reports "$WORK/exp-local" "$EXP"
"$PROJMARK" experiment "$EXP_SPEC" -o "$EXP" --farm slurm --cpus 1 --mem 1G | grep -q "nothing to submit" ||
  die "a third submission found work"

# --cancel: a new submission cancelled at once leaves nothing queued; its
# dry run lists, a second --cancel finds nothing left.
EXP2=$WORK/exp-cancel
"$PROJMARK" experiment "$EXP_SPEC" -o "$EXP2" --farm slurm --cpus 1 --mem 1G --time 00:10:00 >/dev/null ||
  die "experiment --farm slurm (to cancel) failed"
"$PROJMARK" experiment --cancel "$EXP2" --dry-run | tee "$WORK/exp-cancel-dry.log"
grep -q "^would cancel report " "$WORK/exp-cancel-dry.log" || die "--cancel --dry-run does not list the report job"
"$PROJMARK" experiment --cancel "$EXP2" | tee "$WORK/exp-cancel.log"
grep -q "^cancelled report " "$WORK/exp-cancel.log" || die "--cancel did not cancel the report job"
wait_jobs "$(exp_job_ids "$EXP2")" 60
"$PROJMARK" experiment --cancel "$EXP2" | grep -q "^0 of 6 recorded jobs were queued or running" ||
  die "jobs of $EXP2 still queued or running after --cancel"
"$PROJMARK" experiment --status "$EXP2" | grep -q ", 0 submitted," || die "--status shows submitted jobs after --cancel"
say "--cancel: $(grep -c '^cancelled' "$WORK/exp-cancel.log") of 6 jobs cancelled, none left"

say "all Slurm checks passed in $(($(date +%s) - T0)) s"
