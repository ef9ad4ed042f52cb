#!/usr/bin/env bash
# Kills a run mid-way and resumes it; the resumed run must give the same files as an
# uninterrupted one, byte for byte. Also the full-disk cases (via /dev/full).
#
#   resume_check.sh FIRN SCENE_DIR SCENE WORK SIGNAL [--set k=v ...]
#
# SIGNAL: KILL (the run dies; the last periodic checkpoint is resumed) or INT (the run
# writes a checkpoint, says how to continue and exits with 130), TERM (the same, 143), or DISK (full disk:
# a checkpoint that cannot be written stops the run with status 1 and a message, and
# a resumed run whose output cannot be written stops and keeps the checkpoint).
#
# FIRN_LAUNCH, when set, starts every run under it (for example "mpirun -np 2": a run over MPI
# ranks, whose checkpoint is a manifest and a file a rank); SIGNAL may then be USR1, which mpirun
# passes on to the ranks (exit status 138), and KILL kills the launcher's whole process group.
set -u
firn=$1 scene_dir=$2 scene=$3 work=$4 signal=$5
shift 5
sets=("$@")
stem=${scene%.lua}
read -r -a launch <<<"${FIRN_LAUNCH:-}"
group=()  # under a launcher: its own process group
[ ${#launch[@]} -gt 0 ] && group=(setsid)
# signal_run SIG: the run; under a launcher its ranks (its children) first, then the launcher and
# its group, so that a stopped job writes nothing more.
signal_run() {
  if [ ${#launch[@]} -gt 0 ]; then
    pkill -"$1" -P "$pid" 2>/dev/null
    kill -"$1" -- "-$pid" 2>/dev/null
  fi
  kill -"$1" "$pid" 2>/dev/null
}
fail() { echo "FAIL: $*"; exit 1; }
rm -rf "$work" && mkdir -p "$work" || fail "cannot make $work"
cd "$scene_dir" || fail "no $scene_dir"

# Starts a run with checkpoints every 0.06 s in the background; waits until a checkpoint exists.
start_checkpointed_run() {
  local out=$1 log=$2
  "${group[@]}" "${launch[@]}" "$firn" run "$scene" "${sets[@]}" --threads 1 --out "$out" --checkpoint-every 0.001 >"$log" 2>&1 &
  pid=$!
  for _ in $(seq 1 600); do
    [ -s "$out/checkpoint.firn" ] && return 0
    kill -0 "$pid" 2>/dev/null || fail "the run ended before its first checkpoint: $(tail -3 "$log")"
    sleep 0.05
  done
  fail "no checkpoint after 30 s"
}

if [ "$signal" = DISK ]; then
  [ -w /dev/full ] || { echo "no /dev/full: skipped"; exit 0; }
  # 1. The checkpoint cannot be written: the run stops, saying why.
  mkdir -p "$work/full"
  ln -s /dev/full "$work/full/checkpoint.firn.tmp"
  "$firn" run "$scene" "${sets[@]}" --threads 1 --out "$work/full" --checkpoint-every 0.001 >"$work/full.log" 2>&1
  status=$?
  [ $status -eq 1 ] || fail "status $status with a full disk at the checkpoint (expected 1): $(tail -3 "$work/full.log")"
  grep -q "checkpoint not written, the run stops" "$work/full.log" || fail "no message: $(tail -3 "$work/full.log")"
  grep -q "No space left on device" "$work/full.log" || fail "the message does not say why: $(tail -3 "$work/full.log")"
  # 2. A checkpoint exists, the output cannot be written: the resumed run stops and the checkpoint stays.
  start_checkpointed_run "$work/run" "$work/run.log"
  kill -KILL "$pid"; wait "$pid" 2>/dev/null
  cp "$work/run/checkpoint.firn" "$work/saved.firn"
  # Resuming with other parameters is refused, saying which.
  "$firn" run "$scene" "${sets[@]}" --set seed=7 --threads 1 --out "$work/run" --resume "$work/run" >"$work/other.log" 2>&1
  status=$?
  [ $status -eq 1 ] || fail "status $status resuming with another --set (expected 1)"
  grep -q "give the same --set values as the run that wrote the checkpoint" "$work/other.log" ||
    fail "no message for another --set: $(tail -3 "$work/other.log")"
  csv=$(cd "$work/run" && ls *.csv | head -1)
  ln -s /dev/full "$work/run/$csv.tmp"
  "$firn" run "$scene" "${sets[@]}" --threads 1 --out "$work/run" --resume "$work/run" >"$work/resume.log" 2>&1
  status=$?
  [ $status -eq 1 ] || fail "status $status with a full disk on resume (expected 1): $(tail -3 "$work/resume.log")"
  grep -q "cannot write .*$csv: No space left on device" "$work/resume.log" ||
    fail "the message does not name $csv and the reason: $(tail -3 "$work/resume.log")"
  cmp -s "$work/run/checkpoint.firn" "$work/saved.firn" || fail "the checkpoint was lost or changed"
  echo "ok: full disk stops the run with a message and keeps the checkpoint"
  exit 0
fi

"${launch[@]}" "$firn" run "$scene" "${sets[@]}" --threads 1 --out "$work/whole" >"$work/whole.log" 2>&1 ||
  fail "the uninterrupted run failed: $(tail -3 "$work/whole.log")"
# Killed once a checkpoint past 60 % (or RESUME_AT %) of the uninterrupted run's steps is
# written: past its first sim:run in most scenes. Counted in steps, not wall time, so that the machine's load does not
# move the kill past the run's end.
total_steps=$(sed -n 's/^firn: ran \([0-9]*\) steps.*/\1/p' "$work/whole.log" | awk '{ s += $1 } END { print s + 0 }')
[ "$total_steps" -gt 0 ] || fail "the uninterrupted run printed no 'firn: ran N steps'"
last_checkpoint_step() {
  local step
  step=$(sed -n 's/^firn: checkpoint at step \([0-9]*\):.*/\1/p' "$work/cut.log" | tail -n 1)
  echo "${step:-0}"
}
at=${RESUME_AT:-60}
# A SIGKILL is sent to a stopped run. One that ended in the moment between the last poll and the
# signal (a finished run removes its checkpoint) is tried again, cut earlier.
for attempt in 1 2 3; do
  rm -rf "$work/cut"
  start_checkpointed_run "$work/cut" "$work/cut.log"
  while kill -0 "$pid" 2>/dev/null && [ "$(last_checkpoint_step)" -lt $((at * total_steps / 100)) ]; do
    sleep 0.02
  done
  if [ "$signal" = KILL ]; then
    signal_run STOP && [ -s "$work/cut/checkpoint.firn" ] && signal_run KILL && break
  else
    kill -"$signal" "$pid" 2>/dev/null && break
  fi
  signal_run KILL
  wait "$pid" 2>/dev/null
  [ $attempt -lt 3 ] || fail "the run ended before it was killed, three times (last checkpoint at step $(last_checkpoint_step) of $total_steps)"
  echo "attempt $attempt: the run ended before it was killed; again, cut at $((at / 2)) %"
  at=$((at / 2))
done
wait "$pid"
status=$?
if [ "$signal" = INT ] || [ "$signal" = TERM ] || [ "$signal" = USR1 ]; then
  want=130
  [ "$signal" = TERM ] && want=143
  [ "$signal" = USR1 ] && want=138
  [ $status -eq $want ] || fail "status $status after SIG$signal (expected $want): $(tail -3 "$work/cut.log")"
  grep -q "checkpoint written to .*continue with" "$work/cut.log" || fail "no resume hint: $(tail -3 "$work/cut.log")"
fi
[ -s "$work/cut/checkpoint.firn" ] || fail "no checkpoint left"
if [ -n "${FIRN_LAUNCH_OTHER:-}" ]; then
  # A checkpoint over ranks is resumed on as many ranks only: refused on another count and as one
  # process, saying how to resume it, and left as it was.
  read -r -a other <<<"$FIRN_LAUNCH_OTHER"
  before=$(cat "$work/cut/checkpoint.firn" "$work/cut/checkpoint_ranks"/* | md5sum)
  ranks=$(sed -n 's/.*-np \([0-9]*\).*/\1/p' <<<"${FIRN_LAUNCH}")
  for how in other alone; do
    if [ $how = other ]; then cmd=("${other[@]}" "$firn"); else cmd=("$firn"); fi
    "${cmd[@]}" run "$scene" "${sets[@]}" --threads 1 --out "$work/cut" --resume "$work/cut" >"$work/refused.log" 2>&1
    status=$?
    [ $status -eq 1 ] || fail "resuming $how: status $status (expected 1): $(tail -3 "$work/refused.log")"
    grep -q "is the checkpoint of a run over $ranks MPI ranks.*resume it with mpirun -np $ranks" "$work/refused.log" ||
      fail "resuming $how: no message naming $ranks ranks: $(tail -3 "$work/refused.log")"
  done
  [ "$(cat "$work/cut/checkpoint.firn" "$work/cut/checkpoint_ranks"/* | md5sum)" = "$before" ] ||
    fail "a refused resume changed the checkpoint"
fi
"${launch[@]}" "$firn" run "$scene" "${sets[@]}" --threads 1 --out "$work/cut" --resume "$work/cut" >"$work/resume.log" 2>&1 ||
  fail "the resumed run failed: $(tail -5 "$work/resume.log")"
grep -q "firn: resumed from" "$work/resume.log" || fail "the run did not resume (done before the kill?)"
[ ! -e "$work/cut/checkpoint.firn" ] || fail "the finished run left its checkpoint"
[ ! -e "$work/cut/checkpoint_ranks" ] || fail "the finished run left its ranks' checkpoint files"
# Every file the uninterrupted run wrote, the same.
count=0
for file in "$work/whole"/*; do
  name=$(basename "$file")
  # The run's record and log hold times; the resumed run's log holds both parts.
  [ "$name" = run.json ] || [ "$name" = log.txt ] && continue
  cmp -s "$file" "$work/cut/$name" || fail "$name differs after the resume"
  count=$((count + 1))
done
[ $count -gt 2 ] || fail "only $count files written"
# The printed results, the same.
# (Under mpirun stdout and stderr are forwarded apart, so a result line may follow a progress
# line's start.)
results() { grep -o 'result [A-Za-z0-9_]* = .*' "$1"; }
diff <(results "$work/whole.log") <(results "$work/resume.log") || fail "the results differ"
echo "ok: killed by SIG$signal at $(grep -o 'step [0-9]*, t = [^,]*' "$work/resume.log"), resumed: $count files identical"
