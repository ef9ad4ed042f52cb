#!/usr/bin/env bash
# A run's record and log (docs/output.md), and output folders that do not mix runs:
#   run_record_check.sh FIRN SCENE_DIR WORK
# - a finished run's run.json: version, commit, build, command line, every parameter with
#   its value and whether --set gave it, threads, ranks, host, times, steps, results with
#   units and the paper's values, exit status 0; log.txt: both streams, in order, while
#   stdout and stderr still get their own lines; --quiet keeps the progress off the terminal
#   (not out of the log), --verbose adds a line per sim:run;
# - a failed run's run.json: status, exit status 1 and the reason (a blow-up's too); a folder
#   holding only a failed run's record is used again;
# - Ctrl-C: run.json "interrupted", 130; then a fresh run into that folder is refused (exit 2,
#   naming the folder, suggesting --resume and --overwrite) and the checkpoint stays, byte for
#   byte; --resume continues it (the log goes on); --overwrite replaces it;
# - a folder with another run's files is refused (exit 2) and --overwrite clears them;
# - two runs at once in one folder: the second is refused naming the first one's process.
set -u
firn=$1 scenes=$2 work=$3
fail() { echo "FAIL: $*"; exit 1; }
rm -rf "$work" && mkdir -p "$work" || fail "cannot make $work"
cd "$work" || fail "no $work"
# json FILE EXPR: prints the Python expression EXPR of the record r (json.load of FILE).
json() { python3 -c 'import json, sys; r = json.load(open(sys.argv[1])); print(eval(sys.argv[2]))' "$1" "$2"; }
expect() {  # expect FILE EXPR WANT
  local got
  got=$(json "$1" "$2") || fail "cannot read $2 from $1"
  [ "$got" = "$3" ] || fail "$1: $2 is '$got', not '$3'"
}

# A scene that prints through Lua's print, then steps (progress on stderr), then reports.
cat > printing.lua <<'LUA'
local p = firn.params { layers = 1, speed = 0.1, time = 1e-4, note = "plain", fast = false }
print("scene: before the run, layers " .. p.layers)
local ice = firn.material { name = "ice", density = 917, young = 9e9, poisson = 0.3, friction = 0.3,
                            restitution = 0.2 }
local sim = firn.simulation { timestep = 1e-7, gravity = { 0, 0, -9.81 }, contact = "hertz_mindlin" }
sim:lattice { min = { 0, 0, 0.5e-3 }, max = { 2e-3, 2e-3, 0.5e-3 + (p.layers - 1) * 1e-3 }, spacing = 1e-3,
              radius = 0.5e-3, material = ice }
local mover = sim:particles { positions = { { -5e-3, 0, 5e-3 } }, radius = 0.5e-3, material = ice,
                              velocity = { p.speed, 0, 0 } }
sim:plane { name = "floor", point = { 0, 0, 0 }, normal = { 0, 0, 1 }, material = ice }
sim:record { file = "toy.csv", every = p.time / 10, columns = { "time", "kinetic_energy" } }
sim:run { time = p.time }
firn.result("distance", sim:particle(mover.first).position[1] + 5e-3, "m", "speed x time")
firn.result("particles", sim:particle_count(), "-")
print("scene: after the results")
LUA

# 1. A finished run.
"$firn" run printing.lua --set layers=2 --set note=x --threads 1 --out ok >ok.out 2>ok.err ||
  fail "the run failed: $(cat ok.err)"
r=ok/run.json
[ -f "$r" ] || fail "no ok/run.json"
[ -f ok/log.txt ] || fail "no ok/log.txt"
expect $r 'r["status"]' finished
expect $r 'r["exit_status"]' 0
expect $r 'r["reason"]' ""
expect $r 'r["version"] == "'"$("$firn" --version)"'"' True
expect $r 'len(r["commit"]) >= 7' True
expect $r 'r["build"]["type"] != "" and "openmp" in r["build"]' True
expect $r '"--set layers=2 --set note=x" in r["command_line"]' True
expect $r 'r["parameters"]["layers"] == {"value": 2, "default": 1, "set": True}' True
expect $r 'r["parameters"]["speed"] == {"value": 0.1, "default": 0.1, "set": False}' True
expect $r 'r["parameters"]["note"]["value"], r["parameters"]["fast"]["value"]' "('x', False)"
expect $r 'sorted(r["parameters"])' "['fast', 'layers', 'note', 'speed', 'time']"
expect $r 'r["set"]' "{'layers': '2', 'note': 'x'}"
expect $r 'r["threads"], r["ranks"]' "(1, 1)"
expect $r 'r["host"]["name"] != "" and r["host"]["cpus"] >= 1' True
expect $r 'r["start_time"] <= r["end_time"] and r["start_time"].endswith("Z")' True
expect $r '0 < r["wall_s"] < 600 and r["cpu_s"] >= 0' True
expect $r 'r["steps"]' 1000
expect $r 'r["particle_steps"]' 19000.0
expect $r '0 < r["timestep_fraction"] < 1 and r["particle_steps_per_s"] > 0' True
expect $r '[(x["name"], x["unit"], x["paper"]) for x in r["results"]]' "[('distance', 'm', 'speed x time'), ('particles', '-', None)]"
expect $r 'abs(r["results"][0]["value"] - 1e-5) < 1e-6 and r["results"][1]["value"] == 19' True
# The log: both streams in the order printed; the terminal still gets each stream apart.
order=$(grep -n -e '^scene: before' -e '^firn: ran ' -e '^result distance' -e '^scene: after' ok/log.txt | cut -d: -f2- | cut -c1-14)
[ "$order" = "$(printf 'scene: before \nfirn: ran 1000\nresult distanc\nscene: after t')" ] ||
  fail "log.txt does not hold the lines in the order printed: $order"
grep -q '^result distance' ok.out && grep -q '^scene: before' ok.out || fail "stdout lost the results or the prints"
! grep -q '^firn: ran' ok.out && grep -q '^firn: ran' ok.err || fail "the progress lines left stderr"
[ "$(cat ok.out ok.err | sort)" = "$(sort ok/log.txt)" ] || fail "log.txt is not what the run printed"
[ ! -e ok/.firn.lock ] || fail "the lock file stayed"

# --quiet: on the terminal only the results and the scene's prints; the log still has it all.
"$firn" run printing.lua --threads 1 --out quiet --quiet >quiet.out 2>quiet.err || fail "the quiet run failed"
[ ! -s quiet.err ] || fail "--quiet printed on stderr: $(cat quiet.err)"
[ "$(grep -c -v -e '^result ' -e '^scene: ' quiet.out)" -eq 0 ] || fail "--quiet printed more than results: $(cat quiet.out)"
grep -q '^firn: ran 1000 steps' quiet/log.txt && grep -q '^result distance' quiet/log.txt || fail "the quiet run's log lacks lines"
# --verbose: where the record goes, and what each sim:run runs.
"$firn" run printing.lua --threads 1 --out verbose --verbose >verbose.out 2>verbose.err || fail "the verbose run failed"
grep -q "^firn: .*the record is verbose/run.json, the log verbose/log.txt" verbose.err &&
  grep -q "^firn: sim:run at printing.lua:12: simulation 1, run 1, 1000 steps of 1e-07 s" verbose.err ||
  fail "--verbose did not say what it runs: $(cat verbose.err)"

# 2. A failed run: the reason, exit status 1.
"$firn" run "$scenes/bad_runtime.lua" --out failed >failed.log 2>&1
status=$?
[ $status -eq 1 ] || fail "bad_runtime.lua exited with $status"
expect failed/run.json 'r["status"], r["exit_status"]' "('failed', 1)"
expect failed/run.json '"bad_runtime.lua:5:" in r["reason"]' True
grep -q 'bad_runtime.lua:5:' failed/log.txt || fail "failed/log.txt lacks the error"
# A folder holding only a failed run's record and log (it wrote nothing else) is used again.
"$firn" run "$scenes/bad_runtime.lua" --out failed >failed2.log 2>&1
status=$?
[ $status -eq 1 ] || fail "a run into a failed run's folder exited with $status, not 1: $(cat failed2.log)"
# A blow-up: status "blew_up", with the watchdog's message.
"$firn" run "$scenes/troubleshooting/blow_up.lua" --threads 1 --out blew >blew.log 2>&1
[ $? -eq 1 ] || fail "blow_up.lua did not exit with 1"
expect blew/run.json 'r["status"], r["exit_status"]' "('blew_up', 1)"
expect blew/run.json '"the simulation blew up" in r["reason"]' True

# 3. Another run's files: refused, exit 2, nothing touched; --overwrite replaces them.
cp ok/toy.csv saved.csv
"$firn" run printing.lua --threads 1 --out ok >again.log 2>&1
status=$?
[ $status -eq 2 ] || fail "a run into a folder with another run's files exited with $status, not 2"
grep -q "firn: ok holds another run's files (log.txt, run.json, toy.csv): give --overwrite to replace them, or another folder with --out (nothing was run)" again.log ||
  fail "the refusal does not name the folder and the way out: $(cat again.log)"
cmp -s ok/toy.csv saved.csv && expect ok/run.json 'r["set"]' "{'layers': '2', 'note': 'x'}"
echo "a user's file" >ok/notes.txt
"$firn" run printing.lua --threads 1 --out ok --overwrite >over.log 2>&1 || fail "--overwrite failed: $(cat over.log)"
expect ok/run.json 'r["set"]' "{}"
[ -f ok/notes.txt ] || fail "--overwrite removed a file that no run wrote"
grep -q "firn: ok holds" ok/log.txt && fail "the refused run wrote into the folder's log"

# 4. Ctrl-C: a checkpoint and run.json "interrupted"; a fresh run keeps the checkpoint.
"$firn" run printing.lua --set time=1 --threads 1 --out long >long.log 2>&1 &
pid=$!
for _ in $(seq 1 400); do
  grep -q '^firn: t = ' long/log.txt 2>/dev/null && break
  sleep 0.05
done
expect long/run.json 'r["status"], r["exit_status"], r["end_time"]' "('running', None, None)"
expect long/run.json 'r["pid"]' $pid
# 5. A second run into that folder while it runs: refused naming the first one's process.
"$firn" run printing.lua --threads 1 --out long --overwrite >second.log 2>&1
status=$?
[ $status -eq 2 ] || fail "a second run into a busy folder exited with $status, not 2"
grep -q "firn: long is being written by another firn run (process $pid): wait for it to end, or give this run another folder with --out" second.log ||
  fail "the second run's message does not name the first one's process: $(cat second.log)"
kill -INT $pid
wait $pid
status=$?
[ $status -eq 130 ] || fail "the run stopped with $status after Ctrl-C, not 130"
expect long/run.json 'r["status"], r["exit_status"]' "('interrupted', 130)"
expect long/run.json '"checkpoint written to" in r["reason"] and r["steps"] > 0 and r["wall_s"] > 0' True
[ -s long/checkpoint.firn ] || fail "no checkpoint after Ctrl-C"
cp long/checkpoint.firn saved.firn
"$firn" run printing.lua --set time=1 --threads 1 --out long >fresh.log 2>&1
status=$?
[ $status -eq 2 ] || fail "a fresh run into a folder with a checkpoint exited with $status, not 2"
grep -q "firn: long holds the checkpoint of an unfinished run (long/checkpoint.firn) and its files (.*): continue that run with --resume long, replace it with --overwrite (the checkpoint is lost), or give this run another folder with --out" fresh.log ||
  fail "the refusal does not say how to resume: $(cat fresh.log)"
cmp -s long/checkpoint.firn saved.firn || fail "the checkpoint changed or went"
# --resume goes on in that folder (the log appended), past the refused run.
"$firn" run printing.lua --set time=1 --threads 1 --out long --resume long >resumed.log 2>&1 &
pid=$!
for _ in $(seq 1 400); do
  grep -q '^firn: resumed from' long/log.txt 2>/dev/null && break
  sleep 0.05
done
kill -INT $pid
wait $pid
expect long/run.json 'r["resumed_from"], r["status"]' "('long', 'interrupted')"
[ "$(grep -c '^firn: interrupted at step' long/log.txt)" -eq 2 ] || fail "the resumed run's log did not go on from the first"
"$firn" run printing.lua --threads 1 --out long --overwrite >replace.log 2>&1 || fail "--overwrite failed: $(cat replace.log)"
[ ! -e long/checkpoint.firn ] || fail "--overwrite kept the checkpoint"
expect long/run.json 'r["status"]' finished

# --overwrite and --resume exclude each other.
"$firn" run printing.lua --out long --overwrite --resume long >both.log 2>&1
[ $? -eq 2 ] || fail "--overwrite with --resume is not bad usage"
echo "ok: run.json and log.txt written; folders of other runs refused, checkpoints kept, one run at a time"
