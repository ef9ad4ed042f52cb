#!/usr/bin/env bash
# `firn calibrate` (docs/calibrate.md) on tests/scenes/calibrate_analytic.lua, whose result is
# known exactly, and on a tiny unconfined compression; one case per call:
#
#   calibrate_check.sh FIRN SOURCE_DIR WORK CASE
#
# cubic, noisy, resume, plot, out_of_reach, not_monotone, unknown_result, unknown_param,
# bad_target, bad_unit, run_failed, no_convergence, physical. Prints what it ran; exits 1 with FAIL: ...
set -u
firn=$1 src=$2 work=$3 case=$4
scene=$src/tests/scenes/calibrate_analytic.lua
fail() { echo "FAIL: $*"; exit 1; }
rm -rf "$work/$case" && mkdir -p "$work/$case" || fail "cannot make $work/$case"
cd "$work/$case" || exit 1

# calibrate EXPECTED_RC ARGS...: runs firn calibrate, output in $out, fails on another exit status.
calibrate() {
  local want=$1
  shift
  out=$("$firn" calibrate "$@" 2>&1)
  local rc=$?
  echo "\$ firn calibrate $*"
  echo "$out"
  [ "$rc" -eq "$want" ] || fail "exit status $rc, not $want"
}
expect() { grep -qE -- "$1" <<<"$out" || fail "the output does not match '$1'"; }
# field NAME: the column NAME of calibrate_result.csv
field() {
  awk -F, -v name="$1" 'NR == 1 { for (i = 1; i <= NF; i++) col[$i] = i } NR == 2 { print $col[name] }' \
    calibrate_result.csv
}
# check AWK_CONDITION MESSAGE: with v (value), u (uncertainty), s (its scatter part) and abs()
check() {
  awk -v v="$(field value)" -v u="$(field uncertainty)" -v s="$(field scatter_uncertainty)" \
    "function abs(x) { return x < 0 ? -x : x } BEGIN { exit !($1) }" || fail "$2 (value $(field value), uncertainty $(field uncertainty))"
}
rows() { tail -n +2 "$1" | grep -c .; }

case $case in
  cubic)
    # x^3 + x = 10 kPa at x = 2 exactly; the unit as the scene prints it.
    calibrate 0 "$scene" --param x --range 0,4 --target value=10kPa --no-plot --out .
    expect "calibrate: found x = (1\.9999|2\.000)[0-9]* \+- [0-9.e-]+ \(scatter \+- [0-9.e-]+, search \+- "
    expect "stopped: the result is within the tolerance"
    [ "$(field stop)" = tolerance ] || fail "stop $(field stop)"
    check "abs(v - 2) <= u && u > 0 && u < 1e-3" "x does not hold 2 within its uncertainty (< 1e-3)"
    # Every run and point in the tables; a point per run with one seed.
    runs=$(field runs) points=$(field points)
    [ "$runs" = "$points" ] || fail "$runs runs for $points points"
    [ "$(rows calibrate.csv)" = "$runs" ] || fail "calibrate.csv has $(rows calibrate.csv) rows, not $runs"
    [ "$(rows calibrate_points.csv)" = "$points" ] || fail "calibrate_points.csv: not $points rows"
    head -1 calibrate.csv | grep -qx "run,point,x,reused,value_kPa,x_squared,wall_time_s,particle_steps_per_s,timestep_fraction,exit_status,error" ||
      fail "calibrate.csv header: $(head -1 calibrate.csv)"
    grep -q "^| 1 | 1 | 0 | no | 0 | 0 |" calibrate.md || fail "calibrate.md has no row of run 1"
    grep -q "^Target: value = 10kPa. Found x = " calibrate.md || fail "calibrate.md does not say what was found"
    # Brent, not bisection: bisection needs 12 halvings of [0, 4] to 1e-3.
    [ "$points" -le 10 ] || fail "$points points"
    ;;
  noisy | resume)
    # Seeds 1..8 add 0.5 n(seed) kPa: the mean adds 0.03125 kPa, its standard error 0.5 x 1.1575 / sqrt(8).
    args=("$scene" --param x --range 0,4 --target value=10 --set noise=0.5 --seeds 8 --jobs 2 --threads 1 --no-plot --out .)
    calibrate 0 "${args[@]}"
    expect "point 1: x = 0: value = 0.03125 \+- 0.205 kPa \(mean of 8 seeds"
    stop=$(field stop)
    [ "$stop" = scatter ] || [ "$stop" = bracket_scatter ] || fail "stop $stop, not the scatter"
    awk -v e="$(field standard_error_at_value)" 'BEGIN { exit !(e > 0.2045 && e < 0.2047) }' ||
      fail "standard error $(field standard_error_at_value), not 0.2046"
    # The root of the noiseless x^3 + x = 10 within the uncertainty, which is mostly the scatter
    # carried through the slope 13: 0.2046 / 13 = 0.0157.
    check "abs(v - 2) <= u" "the root 2 is not within the uncertainty"
    check "s > 0.0157 * 0.7 && s < 0.0157 * 1.3 && u < 1.5 * s" "the uncertainty is not the scatter carried to x"
    runs=$(field runs)
    [ "$runs" = $(( $(field points) * 8 )) ] || fail "$runs runs for $(field points) points of 8 seeds"
    [ "$(rows calibrate.csv)" = "$runs" ] || fail "calibrate.csv has $(rows calibrate.csv) rows, not $runs"
    [ "$(grep -c ' done in ' <<<"$out")" = "$runs" ] || fail "not $runs runs done"
    first=$out value=$(field value)
    if [ "$case" = resume ]; then
      # A rerun into the folder reuses every run: no child run, the same value.
      logs_before=$(stat -c %Y run_*/log.txt | sort | md5sum)
      calibrate 0 "${args[@]}"
      expect "\(0 new, $runs reused from an earlier calibration\)"
      [ "$(grep -c ' done in ' <<<"$out")" = 0 ] || fail "the rerun ran runs again"
      [ "$(grep -c ' reused: value = ' <<<"$out")" = "$runs" ] || fail "the rerun did not reuse $runs runs"
      [ "$(field value)" = "$value" ] || fail "the rerun found $(field value), not $value"
      [ "$(stat -c %Y run_*/log.txt | sort | md5sum)" = "$logs_before" ] || fail "a log was rewritten"
      grep -c ",yes," calibrate.csv | grep -qx "$runs" || fail "calibrate.csv does not mark the runs reused"
      # A run that did not finish (its record gone, as when the calibration is killed) runs again.
      rm run_003/calibrate_run.txt run_010/calibrate_run.txt
      calibrate 0 "${args[@]}"
      expect "\(2 new, $((runs - 2)) reused"
      [ "$(grep -c ' done in ' <<<"$out")" = 2 ] || fail "not 2 runs ran again"
      [ "$(field value)" = "$value" ] || fail "found $(field value), not $value"
      # Resumed from another folder with the scene by another path, and with a record that names
      # its scene relative to a folder unknown here (as older records did): every run reused.
      sed -i "s|^arg $scene\$|arg elsewhere/calibrate_analytic.lua|" run_001/calibrate_run.txt
      grep -qx "arg elsewhere/calibrate_analytic.lua" run_001/calibrate_run.txt || fail "run_001's record names no scene"
      here=$PWD
      cd "$src/tests" || exit 1
      calibrate 0 scenes/calibrate_analytic.lua "${args[@]:1:15}" --out "$here"
      cd "$here" || exit 1
      expect "\(0 new, $runs reused from an earlier calibration\)"
      [ "$(field value)" = "$value" ] || fail "resumed from elsewhere, found $(field value), not $value"
      # Another target in the same folder reuses the runs it shares (the ends at least).
      calibrate 0 "$scene" --param x --range 0,4 --target value=30 --set noise=0.5 --seeds 8 --jobs 2 --threads 1 \
        --no-plot --out .
      expect "\(([0-9]+) new, (1[6-9]|[2-9][0-9]) reused"
      check "abs(v - 3) <= u" "the root 3 of x^3 + x = 30 is not within the uncertainty"
    fi
    ;;
  plot)
    calibrate 0 "$scene" --param x --range 0,4 --target value=10kPa --set noise=0.5 --seeds 4 --jobs 2 --out .
    if /usr/bin/python3 -c "import matplotlib" 2>/dev/null || python3 -c "import matplotlib" 2>/dev/null; then
      expect "calibrate: plot \./calibrate\.png"
      [ "$(head -c 8 calibrate.png | od -An -tx1 | tr -d ' \n')" = 89504e470d0a1a0a ] || fail "calibrate.png is not a PNG"
      [ "$(stat -c %s calibrate.png)" -gt 20000 ] || fail "calibrate.png is too small to hold the plot"
    else
      expect "calibrate: no plot: python3 (has no matplotlib|was not found)"
    fi
    ;;
  out_of_reach)
    calibrate 1 "$scene" --param x --range 0,4 --target value=100kPa --no-plot --out .
    expect "firn: calibrate: the target value = 100 kPa is outside what x in \[0, 4\] reaches: value is 0 kPa at x = 0 and 68 kPa at x = 4; widen --range"
    [ "$(field stop)" = not_bracketed ] && [ -z "$(field value)" ] || fail "calibrate_result.csv: $(tail -1 calibrate_result.csv)"
    [ "$(field points)" = 2 ] || fail "more than the two ends evaluated"
    ;;
  not_monotone)
    calibrate 1 "$scene" --param x --range 0,1 --set shape=bump --target value=0.5 --no-plot --out .
    expect "firn: calibrate: value is not monotone in x over \[0, 1\]: 2.5 kPa at x = 0.5 but 1 kPa at x = 1 .*narrow --range"
    ;;
  unknown_result)
    calibrate 2 "$scene" --param x --range 0,4 --target strength=1kPa --no-plot --out .
    expect "firn: calibrate: .*calibrate_analytic.lua reports no result 'strength'; it reports: value, x_squared"
    ! ls -d run_* 2>/dev/null || fail "runs were started"
    ;;
  unknown_param)
    calibrate 2 "$scene" --param y --range 0,4 --target value=1 --no-plot --out .
    expect "firn: calibrate: the scene has no such parameter: .*no firn.params call declares 'y' .*did you mean 'x'"
    calibrate 2 "$scene" --param x --range 0,4 --target value=1 --seeds 2 --seed-param sed --no-plot --out .
    expect "no firn.params call declares 'sed'"
    ! ls -d run_* 2>/dev/null || fail "runs were started"
    ;;
  bad_target)
    calibrate 2 "$scene" --param x --range 0,4 --target value --out .
    expect "--target: expects RESULT=VALUE\[UNIT\], got 'value' \(no '='\)"
    calibrate 2 "$scene" --param x --range 0,4 --target value=ten --out .
    expect "--target: expects RESULT=VALUE\[UNIT\], got 'value=ten' \(no number after '='\)"
    calibrate 2 "$scene" --param x --range 0,4 --target =3 --out .
    expect "\(no result name\)"
    calibrate 2 "$scene" --param x --range 4,0 --target value=3 --out .
    expect "--range: expects LO < HI, got '4,0'"
    calibrate 2 "$scene" --param x --range 0 --target value=3 --out .
    expect "--range: expects LO,HI \(two numbers\), got '0'"
    calibrate 2 "$scene" --param x --range 0,4 --target value=3 --set x=1 --out .
    expect "--set: 'x' is the calibrated parameter"
    calibrate 2 "$scene" --param seed --range 1,4 --target value=3 --seeds 2 --out .
    expect "--param: 'seed' is the seed parameter that --seeds sets to 1..K"
    ! ls -d run_* 2>/dev/null || fail "runs were started"
    ;;
  bad_unit)
    calibrate 2 "$scene" --param x --range 0,4 --target value=10Pa --no-plot --out .
    expect "firn: calibrate: the scene prints value in kPa, the target 10Pa is in Pa: give it in kPa or without a unit"
    # The unit spelled with a space, and a dimensionless result with its '-'.
    calibrate 0 "$scene" --param x --range 0,4 --target "value=10 kPa" --no-plot --out .
    calibrate 0 "$scene" --param x --range 0,4 --target x_squared=4- --no-plot --out .
    check "abs(v - 2) <= u" "x^2 = 4 not at 2"
    ;;
  run_failed)
    # The run at x = 4 fails (the check, at x = 0, passes): status 1, the run and its error named.
    calibrate 1 "$scene" --param x --range 0,4 --target value=10 --set fail_above=3.5 --no-plot --out .
    expect "firn: calibrate: run 2 \(x=4\) failed \(exit status 1\): .*calibrate_analytic.lua:[0-9]+: x = 4 is above fail_above = 3.5; see \./run_002/log.txt"
    grep -q '^2,2,4,no,,,[0-9.]*,,,1,' calibrate.csv || fail "calibrate.csv has no failed row of run 2: $(cat calibrate.csv)"
    ;;
  no_convergence)
    calibrate 1 "$scene" --param x --range 0,4 --target value=10 --max-points 4 --no-plot --out .
    expect "firn: calibrate: no convergence in 4 points \(--max-points 4\): the bracket is \["
    ;;
  physical)
    # The bond ratio of the smoke unconfined compression (147 spheres) at which its strength is
    # 18 kPa: 12.0 kPa at ratio 0.2 and 20.0 kPa at 0.3 for packing seed 1. The curve is jagged
    # (19.8 kPa at 0.278, 16.2 at 0.311): the search, on the record's full digits, stays on a
    # rising stretch for this target (a search for 15 kPa meets a dip at 0.245-0.253).
    calibrate 0 "$src/scenes/unconfined_compression.lua" --param ratio --range 0.1,0.4 \
      --target compressive_strength=18kPa --tolerance 0.5 --set fidelity=smoke --set seed=1 --jobs 2 --threads 1 \
      --no-plot --out .
    check "v > 0.2 && v < 0.3" "the ratio is not between 0.2 and 0.3"
    awk -v m="$(field mean_at_value)" 'BEGIN { exit !(m >= 17.5 && m <= 18.5) }' ||
      fail "the strength at the value found is $(field mean_at_value) kPa, not 18 +- 0.5"
    [ "$(field unit)" = kPa ] || fail "unit $(field unit)"
    ;;
  stopped)
    # A calibration stopped while its runs step (SIGTERM to it and its runs, as a batch system's
    # limit sends) goes on when run again: the runs it had started resume from the checkpoints
    # they wrote on the signal, and it finds what an uninterrupted calibration finds.
    args=("$src/scenes/unconfined_compression.lua" --param ratio --range 0.1,0.2 --target compressive_strength=3kPa
          --tolerance 0.3 --set fidelity=smoke --set seed=1 --set speed=0.01 --jobs 2 --threads 1 --no-plot)
    calibrate 0 "${args[@]}" --out whole
    value=$(cd whole && field value)
    for attempt in 1 2 3; do
      rm -rf cut
      setsid "$firn" calibrate "${args[@]}" --out cut >cut.log 2>&1 &
      pid=$!
      # Both first runs stepping (their second frame written), then the signal.
      for _ in $(seq 1 400); do
        [ -e cut/run_001/particles_000001.vtp ] && [ -e cut/run_002/particles_000001.vtp ] && break
        sleep 0.02
      done
      kill -TERM -- "-$pid" 2>/dev/null
      wait "$pid"
      # (The calibration ends at once; its runs end when their checkpoints are written.)
      for _ in $(seq 1 500); do pgrep -g "$pid" >/dev/null || break; sleep 0.02; done
      [ -s cut/run_001/checkpoint.firn ] && [ -s cut/run_002/checkpoint.firn ] && break
      [ $attempt -lt 3 ] || fail "the stopped runs left no checkpoints, three times: $(tail -3 cut.log)"
    done
    grep -qx "exit_status -1" cut/run_001/calibrate_run.txt || fail "run 1's record does not say it was started"
    calibrate 0 "${args[@]}" --out cut
    expect "calibrate: run 1 \(ratio=0.1\) goes on from its checkpoint"
    expect "calibrate: run 2 \(ratio=0.2\) goes on from its checkpoint"
    grep -q "firn: resumed from" cut/run_001/log.txt || fail "run 1 did not resume"
    [ "$(field value)" = "$value" ] 2>/dev/null || [ "$(cd cut && field value)" = "$value" ] ||
      fail "the resumed calibration found $(cd cut && field value), the uninterrupted one $value"
    cmp -s whole/run_001/unconfined_compression.csv cut/run_001/unconfined_compression.csv ||
      fail "run 1's record differs from the uninterrupted calibration's"
    ;;
  *) fail "unknown case $case" ;;
esac
echo "ok: $case"
