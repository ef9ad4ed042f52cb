#!/bin/sh
# package_test.sh BUILD_DIR WORK: cpack -G DEB in BUILD_DIR into WORK, unpack the package into
# WORK/root and run scenes/default.lua from the unpacked files, away from the source tree.
set -eu
build=$1
work=$2
rm -rf "$work"
mkdir -p "$work"
cd "$build"
cpack -G DEB -B "$work" > "$work/cpack.log" 2>&1 || { cat "$work/cpack.log"; exit 1; }
deb=$(ls "$work"/firn_*.deb)
echo "package: $(basename "$deb")"
dpkg-deb -x "$deb" "$work/root"
dpkg-deb -f "$deb" Depends
root=$work/root
# The unpacked program must use the unpacked files: no source tree, no build tree on its paths.
cd "$work"
env -u FIRN_PLUGIN_PATH -u FIRN_RESOURCE_DIR -u FIRN_SCRIPT_DIR "$root/usr/bin/firn" info | grep -E "root/usr/lib/firn/plugins|hertz_mindlin"
env -u FIRN_PLUGIN_PATH -u FIRN_RESOURCE_DIR "$root/usr/bin/firn" run "$root/usr/share/firn/scenes/default.lua" \
  --set time=0.0005 --threads 1 --out "$work/out" --overwrite 2>/dev/null | grep "result floor_force_over_weight"
test -f "$work/out/particles.pvd"
test -f "$root/usr/share/doc/firn/README.md"
test -x "$root/usr/share/firn/scripts/render.py" -o -f "$root/usr/share/firn/scripts/render.py"
# A scene that needs firn.snow reads the unpacked resources.
printf 'firn.result("bond_ratio", firn.snow.rounded{ sintering_hours = 16 }.bond_ratio, "-")\n' > "$work/snow.lua"
env -u FIRN_RESOURCE_DIR "$root/usr/bin/firn" run "$work/snow.lua" --out "$work/out_snow" --overwrite | grep -q "result bond_ratio = 0.298"
echo "run from the package: ok"
