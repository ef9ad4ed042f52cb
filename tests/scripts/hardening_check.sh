#!/usr/bin/env bash
# Hardening cases (issue 29): what firn does with bad meshes, damaged checkpoints, changed
# input files, signals, an endless Lua loop, a broken plugin and bad command-line values.
# Every file a case needs is written here, in WORK.
#
#   hardening_check.sh FIRN WORK CASE [PLUGIN_DIR]
set -u
firn=$1 work=$2 case=$3 plugin_dir=${4:-}
fail() { echo "FAIL: $*"; exit 1; }
rm -rf "$work" && mkdir -p "$work" && cd "$work" || fail "cannot make $work"

# expect STATUS LOG TEXT...: the last command's status was STATUS and LOG holds every TEXT.
expect() {
  local want=$1 log=$2
  shift 2
  [ "$status" -eq "$want" ] || fail "status $status (expected $want): $(tail -5 "$log")"
  for text in "$@"; do
    grep -qF -- "$text" "$log" || fail "no '$text' in the output: $(tail -5 "$log")"
  done
}

# A small scene: spheres on a floor under a meshed plate, with a helper module loaded by
# require and a packing read from a file; STEPS steps in one sim:run.
write_scene() {
  cat >plate.obj <<'OBJ'
v -0.01 -0.01 0.02
v 0.01 -0.01 0.02
v 0.01 0.01 0.02
v -0.01 0.01 0.02
f 1 2 3
f 1 3 4
OBJ
  printf 'x,y,z,radius\n0,0,0.001,0.001\n0.003,0,0.001,0.001\n' >packing.csv
  cat >helper.lua <<'LUA'
return { radius = 1e-3 }
LUA
  cat >scene.lua <<LUA
package.path = "./?.lua;" .. package.path
local helper = require "helper"
local ice = firn.material { density = 917, young = 9e9, poisson = 0.3, friction = 0.3, restitution = 0.2 }
local sim = firn.simulation { timestep = 1e-7, gravity = { 0, 0, -9.81 }, contact = "hertz_mindlin" }
sim:read_packing { file = "packing.csv", material = ice }
sim:particles { positions = { { 0, 0.003, 0.002 } }, radius = helper.radius, material = ice }
sim:plane { point = { 0, 0, 0 }, normal = { 0, 0, 1 }, material = ice }
sim:tool { name = "plate", mesh = "plate.obj", material = ice }
sim:record { file = "ke.csv", every = 1e-5, columns = { "time", "kinetic_energy" } }
sim:run { steps = ${1:-100000000} }
LUA
}

# Starts the scene with a checkpoint every 0.06 s; once one is written, stops it with SIGINT.
checkpointed_and_interrupted() {
  "$firn" run scene.lua --threads 1 --out out --checkpoint-every 0.001 >run.log 2>&1 &
  local pid=$!
  for _ in $(seq 1 600); do
    [ -s out/checkpoint.firn ] && break
    kill -0 "$pid" 2>/dev/null || fail "the run ended before its first checkpoint: $(tail -3 run.log)"
    sleep 0.05
  done
  kill -INT "$pid"
  wait "$pid"
  status=$?
  expect 130 run.log "checkpoint written to"
}

resume() {
  "$firn" run scene.lua --threads 1 --out out --resume out >resume.log 2>&1 &
  local pid=$!
  # The scene never ends by itself: a resume that starts is stopped once it has stepped.
  for _ in $(seq 1 600); do
    grep -q "firn: resumed from" resume.log && break
    kill -0 "$pid" 2>/dev/null || break
    sleep 0.05
  done
  kill -INT "$pid" 2>/dev/null
  wait "$pid"
  status=$?
}

case $case in
  mesh)
    # A PLY whose face list holds a 'comment' line made assimp assert (exit 134) in run and check.
    printf 'ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n%s\n%s\n%s\n' \
      "element face 2" "property list uchar int vertex_indices" "end_header" >bad.ply
    printf '0 0 0\n1 0 0\n0 1 0\n3 0 1 2\ncomment scanner note\n3 0 2 1\n' >>bad.ply
    cat >scene.lua <<'LUA'
local ice = firn.material { density = 917, young = 9e9, poisson = 0.3, friction = 0.3, restitution = 0.2 }
local sim = firn.simulation { timestep = 1e-7, contact = "hertz_mindlin" }
sim:tool { mesh = "bad.ply", material = ice }
LUA
    for command in run check; do
      "$firn" $command scene.lua >$command.log 2>&1
      status=$?
      expect 1 $command.log "scene.lua:3: sim:tool: key 'mesh': mesh file 'bad.ply' (PLY, ASCII) could not be read: face 2 of 2 has no vertices (line 14 is a 'comment' line among the data"
    done
    echo "ok: a PLY with a comment among its faces: exit 1 naming the file, the format and the reason, in run and check"
    ;;
  damaged_checkpoint)
    write_scene
    checkpointed_and_interrupted
    cp out/checkpoint.firn saved.firn
    size=$(stat -c %s saved.firn)
    # One bit flipped at a quarter, half and three quarters of the file: each refused, naming a section.
    for at in $((size / 4)) $((size / 2)) $((3 * size / 4)); do
      cp saved.firn out/checkpoint.firn
      python3 -c "import sys; f = open('out/checkpoint.firn', 'r+b'); f.seek($at); b = f.read(1); f.seek($at); f.write(bytes([b[0] ^ 4]))"
      resume
      expect 1 resume.log "damaged checkpoint: section '" "does not match its checksum"
      grep -q "firn: resumed from" resume.log && fail "a damaged checkpoint was resumed"
    done
    cp saved.firn out/checkpoint.firn
    resume
    expect 130 resume.log "firn: resumed from"
    echo "ok: a flipped bit is refused naming its section: $(grep -o "section '[^']*'" resume.log | head -1)"
    ;;
  changed_input)
    write_scene
    checkpointed_and_interrupted
    cp out/checkpoint.firn saved.firn
    for file in plate.obj packing.csv helper.lua; do
      cp "$file" "$file.saved"
      echo "# changed" >>"$file"
      cp saved.firn out/checkpoint.firn
      resume
      expect 1 resume.log "cannot resume: $work/$file, which the scene read, has changed since"
      mv "$file.saved" "$file"
    done
    cp saved.firn out/checkpoint.firn
    resume
    expect 130 resume.log "firn: resumed from"
    echo "ok: a changed mesh, packing or Lua module is refused, naming it"
    ;;
  lua_loop)
    # An endless loop in the scene's own code, outside sim:run: the first signal stops it.
    printf 'local n = 0\nwhile true do\n  n = n + 1\nend\n' >loop.lua
    for signal in INT TERM; do
      "$firn" run loop.lua --out out_$signal >$signal.log 2>&1 &
      pid=$!
      sleep 1
      kill -$signal "$pid"
      for _ in $(seq 1 100); do kill -0 "$pid" 2>/dev/null || break; sleep 0.05; done
      kill -0 "$pid" 2>/dev/null && { kill -KILL "$pid"; fail "SIG$signal did not stop the Lua loop"; }
      wait "$pid"
      status=$?
      want=130
      [ $signal = TERM ] && want=143
      expect $want $signal.log "interrupted at loop.lua:" "in the scene's Lua code outside sim:run: no checkpoint was written"
    done
    # An endless loop in a callback during sim:run: stopped after its grace.
    write_scene
    sed -i 's/^sim:run/sim:every { interval = 1e-6, call = function() while true do end end }\nsim:run/' scene.lua
    "$firn" run scene.lua --threads 1 --out out_callback >callback.log 2>&1 &
    pid=$!
    sleep 2
    kill -TERM "$pid"
    for _ in $(seq 1 200); do kill -0 "$pid" 2>/dev/null || break; sleep 0.05; done
    kill -0 "$pid" 2>/dev/null && { kill -KILL "$pid"; fail "SIGTERM did not stop the callback's loop"; }
    wait "$pid"
    status=$?
    expect 143 callback.log "firn: SIGTERM: interrupted at scene.lua:10, in a callback or record column that had not returned"
    echo "ok: an endless Lua loop is stopped by the first SIGINT or SIGTERM, naming the line"
    ;;
  plugin)
    [ -n "$plugin_dir" ] || fail "no PLUGIN_DIR"
    cat >scene.lua <<'LUA'
local sim = firn.simulation { timestep = 1e-7, contact = "null_law" }
LUA
    FIRN_PLUGIN_PATH=$plugin_dir "$firn" check scene.lua >check.log 2>&1
    status=$?
    expect 1 check.log "scene.lua:1: firn.simulation: plugin 'null_law': its create() returned no contact law (a null pointer)"
    grep -q "did you mean" check.log && fail "a suggestion for the plugin that failed: $(cat check.log)"
    FIRN_PLUGIN_PATH=$plugin_dir "$firn" info >info.log 2>&1
    status=$?
    expect 0 info.log "null_law" "(the plugin gives no summary)"
    echo "ok: a plugin whose create() returns NULL is refused, without suggesting its own name"
    ;;
  usage)
    printf 'local sim = firn.simulation { timestep = 1e-7, contact = "hertz_mindlin" }\nfirn.result("x", 1, "-")\n' >scene.lua
    "$firn" run scene.lua --checkpoint-every nan >nan.log 2>&1
    status=$?
    expect 2 nan.log "expects a finite number of minutes, 0 or more (0: no checkpoints), got 'nan'"
    "$firn" run scene.lua --threads 0 >threads0.log 2>&1
    status=$?
    expect 2 threads0.log "give 1 to" "threads, not 0 (this machine has"
    [ "$(wc -c <threads0.log)" -lt 400 ] || fail "a long message for --threads 0: $(cat threads0.log)"
    "$firn" run scene.lua --threads 100000 >threads.log 2>&1
    status=$?
    expect 2 threads.log "threads, not 100000 (this machine has"
    if [ -w /dev/full ]; then
      "$firn" run scene.lua --out out >/dev/full 2>full.log
      status=$?
      expect 1 full.log "firn: cannot write to standard output: No space left on device"
    fi
    echo "ok: --checkpoint-every nan, --threads 0 and 100000 refused; a full stdout is an error"
    ;;
  limits)
    cat >scene.lua <<'LUA'
local p = firn.params { n = 10, every = 1e-6, steps = 10 }
local ice = firn.material { density = 917, young = 9e9, poisson = 0.3, friction = 0.3, restitution = 0.2 }
local sim = firn.simulation { timestep = 1e-7, contact = "hertz_mindlin" }
sim:lattice { min = { 0, 0, 0 }, max = { p.n * 1e-3, p.n * 1e-3, p.n * 1e-3 }, spacing = 1e-3, radius = 5e-4, material = ice }
sim:output { every = p.every }
sim:run { steps = p.steps }
LUA
    available_kb=$(awk '/^MemAvailable:/ { print $2 }' /proc/meminfo)
    # 581^3 = 1.96e8 spheres, about 157 GB: refused before anything is allocated.
    if [ "$available_kb" -lt 150000000 ]; then
      "$firn" check scene.lua --set n=580 >memory.log 2>&1
      status=$?
      expect 1 memory.log "scene.lua:4: sim:lattice: would make about 196122941 particles, needing about 157 GB of memory (about 800 bytes a particle), but"
    fi
    # Allocation failure (ulimit -v 2 GB, 171^3 = 5e6 spheres): a message, not an abort.
    if [ "$available_kb" -gt 8000000 ]; then
      (ulimit -v 2000000; exec "$firn" run scene.lua --set n=170 --threads 1 --out out >alloc.log 2>&1)
      status=$?
      expect 1 alloc.log "out of memory: an allocation failed"
    fi
    # An output interval below the step: warned; a run of more than 1e5 frames: refused.
    "$firn" run scene.lua --set every=1e-8 --set steps=20 --threads 1 --out out >below.log 2>&1
    status=$?
    expect 0 below.log "firn: warning: scene.lua:5: sim:output every: 1e-08 s is shorter than the time step 1e-07 s: a frame (a file) is written at every step"
    [ "$(ls out/particles_*.vtp 2>/dev/null | wc -l)" -eq 21 ] || fail "not a frame a step: $(ls out)"
    "$firn" check scene.lua --set every=1e-7 --set steps=2000000 >frames.log 2>&1
    status=$?
    expect 1 frames.log "scene.lua:6: sim:run: sim:output (at scene.lua:5) every 1e-07 s would write about 2e+06 frames (files) in this run of 0.2 s, more than 1e+05: give a larger every"
    echo "ok: a packing larger than the memory refused, allocation failure reported, absurd frame counts refused"
    ;;
  journal)
    # Every sphere read after each of 50 short runs (8,100 sim:particle reads), then a run that
    # is interrupted: the journal stays near 81 bytes a read (it was 296), and the resumed run
    # gives the results and the CSV of an uninterrupted one.
    cat >scene.lua <<'LUA'
local ice = firn.material { density = 917, young = 9e9, poisson = 0.3, friction = 0.3, restitution = 0.2 }
local sim = firn.simulation { timestep = 1e-7, gravity = { 0, 0, -9.81 }, contact = "hertz_mindlin" }
sim:lattice { min = { 0, 0, 1e-3 }, max = { 8e-3, 8e-3, 2e-3 }, spacing = 1e-3, radius = 4e-4, material = ice }
sim:plane { point = { 0, 0, 0 }, normal = { 0, 0, 1 }, material = ice }
local top, speed = 0, 0
for loop = 1, 50 do
  sim:run { steps = 10 }
  for k = 1, sim:particle_count() do
    local q = sim:particle(k)
    top = math.max(top, q.position[3] + q.radius)
    speed = speed + math.abs(q.velocity[3]) + math.abs(q.angular_velocity[1])
  end
end
sim:record { file = "ke.csv", every = 1e-5, columns = { "time", "kinetic_energy" } }
sim:run { steps = 1000000 }  -- long enough (about a second) for the checkpoint to come first
firn.result("top", top, "m")
firn.result("speed", speed, "m/s")
LUA
    "$firn" run scene.lua --threads 1 --out whole >whole.log 2>&1 || fail "the uninterrupted run failed: $(tail -3 whole.log)"
    checkpointed_and_interrupted
    journal=$(sed -n 's/.*(journal \([0-9.e+-]*\) MB).*/\1/p' run.log | tail -1)
    awk -v j="$journal" 'BEGIN { exit !(j * 1e6 / 8100 < 100) }' ||
      fail "the journal is $journal MB for 8,100 reads: more than 100 bytes a read"
    "$firn" run scene.lua --threads 1 --out out --resume out >resume.log 2>&1 || fail "the resume failed: $(tail -3 resume.log)"
    grep -q "firn: resumed from" resume.log || fail "not resumed"
    diff <(grep '^result' whole.log) <(grep '^result' resume.log) || fail "the results differ"
    cmp -s whole/ke.csv out/ke.csv || fail "ke.csv differs after the resume"
    echo "ok: 8,100 sim:particle reads, journal $journal MB, resumed to the same results"
    ;;
  *) fail "unknown case $case" ;;
esac
