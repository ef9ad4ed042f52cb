#!/usr/bin/env bash
# scripts/read_results.py and docs/python.md on a short run of the default scene (1000 spheres,
# 5 frames), and on a run over 2 MPI ranks when MPIEXEC is given:
#   python_check.sh FIRN PYTHON REPO WORK [MPIEXEC]
# - the script's summary: the particle count of the last frame is the run's (its log), the
#   frames are the .pvd's, the CSV's rows and columns and the result line are the run's;
# - read_series: every frame's ids are 0..n-1 once each, radii > 0, and its kinetic energy
#   (from the decoded velocities and radii) is the CSV's kinetic_energy_J at that time (a
#   record the solver writes apart from the frames); VTK's own reader (python3-paraview's
#   vtkmodules), where there is one, decodes every frame to the same arrays, and the last frame
#   rewritten by VTK uncompressed, zlib, LZMA, ASCII and with 64-bit headers reads the same;
# - over ranks: the .pvtp frames' pieces joined hold the 1000 particles once each, the first
#   frame at the positions of the run in one process;
# - a folder without run.json, and a frame cut short: exit status 1, naming the file;
# - every ```python tested block of docs/python.md, in order, in one python3 (with matplotlib).
set -u
firn=$1 python=$2 repo=$3 work=$4 mpiexec=${5:-}
fail() { echo "FAIL: $*"; exit 1; }
rm -rf "$work" && mkdir -p "$work" && cd "$work" || fail "cannot make $work"
reader=$repo/scripts/read_results.py

"$firn" run "$repo/scenes/default.lua" --set time=0.004 --threads 1 --out default --overwrite >run.log 2>&1 ||
  fail "the default scene failed: $(cat run.log)"
"$python" "$reader" default >summary.txt 2>summary.err || fail "read_results.py default exited $?: $(cat summary.err)"
cat summary.txt

# The summary against the run's own files.
want=$(sed -n 's/^firn: \([0-9]*\) particles, .*/\1/p' default/log.txt)
[ "$want" = 1000 ] || fail "default/log.txt does not say 1000 particles: $(cat default/log.txt)"
got=$(sed -n 's/^  last frame (t = 0.004 s): \([0-9]*\) particles, mean speed .*/\1/p' summary.txt)
[ "$got" = "$want" ] || fail "read_results.py says '$got' particles at the last frame, the run's log $want"
frames=$(grep -c '<DataSet ' default/particles.pvd)
files=$(find default -name 'particles_*.vtp' | wc -l)
[ "$frames" -eq 5 ] && [ "$files" -eq 5 ] || fail "the run wrote $files frames and its .pvd lists $frames, not 5"
grep -qx "particles: $frames frames, t = 0 to 0.004 s" summary.txt || fail "read_results.py does not count $frames frames"
rows=$(($(wc -l <default/default.csv) - 1))
columns=$(head -n 1 default/default.csv | sed 's/,/, /g')
grep -qxF "  default.csv: $rows rows; columns $columns" summary.txt ||
  fail "read_results.py does not give default.csv's $rows rows and columns $columns"
result=$(sed -n 's/^result //p' default/log.txt)
[ -n "$result" ] && grep -qxF "  $result" summary.txt || fail "the result line is not the run's: $result"

# Over 2 ranks: frames of pieces.
if [ -n "$mpiexec" ]; then
  OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 "$mpiexec" --oversubscribe -np 2 "$firn" run \
    "$repo/scenes/default.lua" --set time=1e-3 --set every=5e-4 --threads 1 --out ranks2 --overwrite >ranks2.log 2>&1 ||
    fail "the default scene over 2 ranks failed: $(cat ranks2.log)"
  [ -f ranks2/particles_000002_r1.vtp ] || fail "the run over 2 ranks wrote no pieces: $(ls ranks2)"
  "$python" "$reader" ranks2 >summary2.txt 2>summary2.err || fail "read_results.py ranks2 exited $?: $(cat summary2.err)"
  cat summary2.txt
  grep -qx "particles: 3 frames, t = 0 to 0.001 s (pieces over ranks)" summary2.txt &&
    grep -q "^  last frame (t = 0.001 s): 1000 particles, " summary2.txt || fail "read_results.py misreads the pieces"
fi

# The frames decoded, against the CSV, VTK's reader and the run in one process.
"$python" - "$repo" default "${mpiexec:+ranks2}" <<'EOF' || fail "the frames' check stopped (above)"
import os, sys
import numpy as np
repo, serial, ranks = sys.argv[1:4]
sys.path.insert(0, os.path.join(repo, "scripts"))
import read_results as rr

def fail(message):
    print("FAIL:", message)
    sys.exit(1)

def kinetic_energy(f, density=917.0):  # the default scene's ice
    m = density * 4 / 3 * np.pi * f["radius"]**3
    return 0.5 * np.sum(m * np.sum(f["velocity"]**2, axis=1)
                        + 0.4 * m * f["radius"]**2 * np.sum(f["angular_velocity"]**2, axis=1))

def check(folder, n, count):
    listed = rr.read_pvd(os.path.join(folder, "particles.pvd"))
    series = rr.read_series(folder)
    if len(series) != count or [t for t, _ in series] != [t for t, _ in listed]:
        fail(f"{folder}: read_series gives {len(series)} frames, the .pvd lists {len(listed)}")
    table = rr.read_csv(folder, "default")
    for t, f in series:
        where = f"{folder} at t = {t}"
        if not np.array_equal(np.sort(f["id"]), np.arange(n)):
            fail(f"{where}: the ids are not 0..{n - 1}, each once")
        if f["points"].shape != (n, 3) or not np.isfinite(f["points"]).all():
            fail(f"{where}: points of shape {f['points'].shape}, or not finite")
        if f["radius"].shape != (n,) or not (f["radius"] > 0).all():
            fail(f"{where}: radii not all > 0")
        if any(f[k].shape != (n, 3) for k in ("velocity", "angular_velocity", "force")):
            fail(f"{where}: a vector array is not (n, 3)")
        row = table.iloc[int((table["time_s"] - t).abs().argmin())]
        if abs(row["time_s"] - t) > 1e-9:
            fail(f"{where}: no row of default.csv at that time")
        energy, recorded = kinetic_energy(f), row["kinetic_energy_J"]
        if abs(energy - recorded) > 1e-9 * abs(recorded):
            fail(f"{where}: the frame's kinetic energy {energy} J is not default.csv's {recorded} J")
    return series

series = check(serial, 1000, 5)
v = np.linalg.norm(series[-1][1]["velocity"], axis=1)
line = f"mean speed {v.mean():.6g} m/s, max speed {v.max():.6g} m/s"
if line not in open("summary.txt").read():
    fail(f"read_results.py does not print the last frame's '{line}'")
if ranks:
    pieces = check(ranks, 1000, 3)
    a, b = series[0][1], pieces[0][1]
    i, j = np.argsort(a["id"]), np.argsort(b["id"])
    if not (np.array_equal(a["points"][i], b["points"][j]) and np.array_equal(a["radius"][i], b["radius"][j])):
        fail("the first frame over 2 ranks, sorted by id, is not the run in one process")

try:
    from vtkmodules.vtkIOXML import vtkXMLPolyDataReader, vtkXMLPPolyDataReader, vtkXMLPolyDataWriter
    from vtkmodules.util.numpy_support import vtk_to_numpy
except ImportError:
    print("note: no vtkmodules (python3-paraview) in this python3: the frames are not compared with VTK's reader")
    sys.exit(0)

def same(mine, data, where):
    if not np.array_equal(mine["points"], vtk_to_numpy(data.GetPoints().GetData())):
        fail(f"{where}: the points differ from VTK's reader's")
    for arrays in (data.GetPointData(), data.GetCellData()):
        for k in range(arrays.GetNumberOfArrays()):
            a = arrays.GetArray(k)
            if not np.array_equal(mine[a.GetName()], vtk_to_numpy(a)):
                fail(f"{where}: array {a.GetName()} differs from VTK's reader's")

compared = 0
for folder in filter(None, (serial, ranks)):
    for t, path in rr.read_pvd(os.path.join(folder, "particles.pvd")):
        reader = vtkXMLPPolyDataReader() if path.endswith(".pvtp") else vtkXMLPolyDataReader()
        reader.SetFileName(path)
        reader.Update()
        same(rr.read_frame(path), reader.GetOutput(), path)
        compared += 1
last = rr.read_pvd(os.path.join(serial, "particles.pvd"))[-1][1]
reader = vtkXMLPolyDataReader()
reader.SetFileName(last)
reader.Update()
for form in ("none", "zlib", "lzma", "ascii", "zlib64", "none64"):
    writer = vtkXMLPolyDataWriter()
    writer.SetInputData(reader.GetOutput())
    writer.SetFileName(f"rewritten_{form}.vtp")
    if form == "ascii":
        writer.SetDataModeToAscii()
    else:
        writer.SetDataModeToBinary()
        {"none": writer.SetCompressorTypeToNone, "zlib": writer.SetCompressorTypeToZLib,
         "lzma": writer.SetCompressorTypeToLZMA}[form.replace("64", "")]()
    if form.endswith("64"):
        writer.SetHeaderTypeToUInt64()
    writer.SetBlockSize(4096)  # several compressed blocks an array
    writer.Write()
    same(rr.read_frame(f"rewritten_{form}.vtp"), reader.GetOutput(), f"{last} rewritten ({form})")
print(f"the same arrays as VTK's reader in {compared} frames, and in the last one rewritten 6 ways")
EOF

# A folder that is no run, and a frame cut short: exit status 1, naming the file.
mkdir -p norun && cp default/default.csv norun/
"$python" "$reader" norun >norun.out 2>&1
[ $? -eq 1 ] && grep -qx "read_results.py: error: norun has no run.json: not the folder of a firn run" norun.out ||
  fail "a folder without run.json: $(cat norun.out)"
cp -r default cut && head -c 20000 default/particles_000004.vtp >cut/particles_000004.vtp
"$python" "$reader" cut >cut.out 2>&1
[ $? -eq 1 ] && grep -q "^read_results.py: error: cannot read cut/particles_000004.vtp: " cut.out ||
  fail "a frame cut short: $(cat cut.out)"

# docs/python.md's tested blocks, in a folder where out/default (and out/default4) are these runs.
if "$python" -c "import matplotlib" 2>/dev/null; then
  ranked=default  # (the blocks' run over ranks: this one's folder, when there is no MPI)
  [ -n "$mpiexec" ] && ranked=ranks2
  mkdir -p doc/out && ln -s "$repo/scripts" doc/scripts && ln -s ../../default doc/out/default &&
    ln -s ../../$ranked doc/out/default4 || fail "cannot make doc/"
  awk '/^```python tested$/ { on = 1; next } /^```/ { on = 0 } on' "$repo/docs/python.md" >doc/blocks.py
  [ "$(grep -c '^```python tested$' "$repo/docs/python.md")" -ge 5 ] || fail "docs/python.md has under 5 tested blocks"
  (cd doc && MPLBACKEND=Agg "$python" blocks.py >blocks.out 2>&1) || fail "docs/python.md's blocks failed: $(cat doc/blocks.out)"
  [ -s default/kinetic_energy.png ] && [ -s default/speeds.png ] || fail "docs/python.md's plots were not written"
  echo "docs/python.md's blocks ran: $(wc -l <doc/blocks.out) lines printed, 2 plots"
else
  echo "note: no matplotlib in $python: docs/python.md's blocks were not run"
fi
echo "ok: read_results.py reads the run's record, CSV and frames (1000 particles, $frames frames)${mpiexec:+, and frames in pieces over 2 ranks}"
