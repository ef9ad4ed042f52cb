#!/usr/bin/env bash
# A run's report (docs/output.md, "The report"):
#   report_check.sh FIRN SOURCE_DIR WORK CASE [CHROMIUM]
# CASE run: `firn run scenes/default.lua --report` writes WORK/run/report.html holding every
#   result name of run.json, every parameter, and an <img> per CSV record whose PNG (report/...)
#   exists and is not trivial (> 5 KB); the last frame as report/last_frame.png when pvpython and
#   xvfb-run (or a DISPLAY) are there, else the page says "no picture: pvpython not found" (or that
#   xvfb-run was not found); nothing from a
#   network (no http(s) or protocol-relative src/href, no <script>). Then CHROMIUM (headless, every
#   host name unresolvable) screenshots the page at 1200 x 2000 and the screenshot must not be
#   blank (2 % of its pixels or more differ from the background) and must show the plots (pixels of
#   their line colour, matplotlib's C0). Without CHROMIUM that part is skipped, saying so. Last,
#   `firn report DIR --no-render` rewrites the page with the plots and without the picture.
# CASE missing: `firn report` on a folder that does not exist, and on one without run.json: exit
#   status 1 and a message naming the folder.
set -u
firn=$1 src=$2 work=$3 case=$4 chromium=${5:-}
fail() { echo "FAIL: $*"; exit 1; }
python=/usr/bin/python3
[ -x "$python" ] || python=python3
rm -rf "$work" && mkdir -p "$work" || fail "cannot make $work"
cd "$work" || fail "no $work"

case "$case" in
missing)
  for dir in "$work/nonexistent" "$work/empty"; do
    [ "$dir" = "$work/empty" ] && mkdir -p "$dir"
    out=$("$firn" report "$dir" 2>&1)
    rc=$?
    printf '%s\n' "$out"
    [ $rc -eq 1 ] || fail "firn report $dir: exit status $rc, not 1"
    case "$out" in
      *"$dir"*) ;;
      *) fail "firn report $dir: the message does not name the folder" ;;
    esac
    [ -e "$dir/report.html" ] && fail "firn report $dir wrote a report"
  done
  [ "$(printf '%s\n' "$out" | grep -c 'run.json')" -ge 1 ] || fail "the message for a folder without run.json does not say run.json"
  echo "report of a folder without a run: ok"
  ;;

run)
  start=$SECONDS
  run=$work/run
  "$firn" run "$src/scenes/default.lua" --set time=0.004 --threads 1 --out "$run" --overwrite --report >run.out 2>&1
  rc=$?
  cat run.out
  [ $rc -eq 0 ] || fail "firn run --report: exit status $rc"
  [ -f "$run/report.html" ] || fail "no $run/report.html"
  [ -e "$run/report.html.tmp" ] && fail "report.html.tmp left behind"
  echo "run and report: $((SECONDS - start)) s"
  if command -v pvpython >/dev/null && { [ -n "${DISPLAY:-}" ] || command -v xvfb-run >/dev/null; }; then
    picture=yes
  else
    picture=no
  fi

  # check_page RUN_DIR PICTURE(yes|no|skipped): the page against run.json and the CSVs.
  check_page() {
    "$python" - "$1" "$2" <<'EOF'
import glob, html.parser, json, os, sys
run, picture = sys.argv[1], sys.argv[2]
r = json.load(open(os.path.join(run, "run.json")))
text = open(os.path.join(run, "report.html"), encoding="utf-8").read()
bad = []
class Page(html.parser.HTMLParser):
    def __init__(self):
        super().__init__()
        self.imgs, self.links, self.scripts = [], [], 0
    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if tag == "img":
            self.imgs.append(a.get("src", ""))
        if tag == "script":
            self.scripts += 1
        for key in ("src", "href"):
            if a.get(key):
                self.links.append(a[key])
p = Page()
p.feed(text)
for res in r["results"]:
    if res["name"] not in text:
        bad.append("the result %s is not on the page" % res["name"])
for name in r["parameters"]:
    if name not in text:
        bad.append("the parameter %s is not on the page" % name)
for key in ("version", "commit"):
    if str(r[key]) not in text:
        bad.append("run.json's %s is not on the page" % key)
if "--set" not in text:
    bad.append("the page does not say which parameters --set gave")
csvs = sorted(glob.glob(os.path.join(run, "*.csv")) + glob.glob(os.path.join(run, "simulation_*", "*.csv")))
if not csvs:
    bad.append("the run wrote no CSV: nothing to check")
plots = [s for s in p.imgs if s.startswith("report/") and "last_frame" not in s]
if len(plots) != len(csvs):
    bad.append("%d plot <img> for %d CSV files" % (len(plots), len(csvs)))
for c in csvs:
    if os.path.basename(c) not in text:
        bad.append("the record %s is not named on the page" % os.path.basename(c))
for s in plots:
    f = os.path.join(run, s)
    size = os.path.getsize(f) if os.path.isfile(f) else 0
    if size <= 5000:
        bad.append("plot %s: %d bytes (missing or trivial)" % (s, size))
frames = [s for s in p.imgs if "last_frame" in s]
if picture == "yes":
    if len(frames) != 1:
        bad.append("pvpython is on the PATH but the page has %d last-frame pictures" % len(frames))
    for s in frames:
        f = os.path.join(run, s)
        if not os.path.isfile(f) or os.path.getsize(f) <= 5000:
            bad.append("last frame %s missing or trivial" % s)
elif picture == "no":
    if frames or ("no picture: pvpython not found" not in text and "xvfb-run not found" not in text):
        bad.append("without pvpython (or an X display) the page should say 'no picture: pvpython not found'")
elif frames or "no picture: not rendered (--no-render)" not in text:
    bad.append("--no-render: the page should say 'no picture: not rendered (--no-render)'")
for link in p.links:
    if link.startswith(("http:", "https:", "//")) or "://" in link:
        bad.append("the page loads %s from elsewhere" % link)
if p.scripts:
    bad.append("the page has <script>")
for b in bad:
    print("FAIL:", b)
print("page: %d plots, %d last frame, %d results, %d parameters" % (len(plots), len(frames), len(r["results"]),
                                                                    len(r["parameters"])))
sys.exit(1 if bad else 0)
EOF
  }
  check_page "$run" "$picture" || exit 1

  if [ -z "$chromium" ]; then
    echo "SKIPPED the screenshot: no chromium on this machine (Debian: chromium)"
  else
    shot=$work/shot.png
    # No network: every host name fails to resolve, so a page that needs one shows it.
    timeout 120 "$chromium" --headless=new --no-sandbox --disable-gpu --hide-scrollbars \
      --user-data-dir="$work/chromium_profile" --host-resolver-rules="MAP * ~NOTFOUND" \
      --screenshot="$shot" --window-size=1200,2000 "file://$run/report.html" >chromium.log 2>&1
    rc=$?
    [ -s "$shot" ] || { tail -n 5 chromium.log; fail "chromium (exit status $rc) wrote no screenshot $shot"; }
    "$python" - "$shot" <<'EOF' || exit 1
import struct, sys, zlib
from collections import Counter

def pixels(path):
    """RGB tuples of a PNG: with PIL when there is one, else decoded here (8-bit RGB/RGBA)."""
    try:
        from PIL import Image
        im = Image.open(path).convert("RGB")
        return im.size, list(im.getdata())
    except ImportError:
        pass
    data = open(path, "rb").read()
    assert data[:8] == b"\x89PNG\r\n\x1a\n", "not a PNG"
    pos, idat = 8, b""
    while pos < len(data):
        n, kind = struct.unpack(">I4s", data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + n]
        if kind == b"IHDR":
            w, h, depth, ctype, _, _, interlace = struct.unpack(">IIBBBBB", body)
        elif kind == b"IDAT":
            idat += body
        pos += 12 + n
    assert depth == 8 and ctype in (2, 6) and not interlace, "PNG kind not handled"
    bpp = 3 if ctype == 2 else 4
    raw, stride = zlib.decompress(idat), w * bpp
    out, prev, i = [], bytearray(stride), 0
    for _ in range(h):
        f, line = raw[i], bytearray(raw[i + 1:i + 1 + stride])
        i += 1 + stride
        for x in range(stride):
            a = line[x - bpp] if x >= bpp else 0
            b = prev[x]
            c = prev[x - bpp] if x >= bpp else 0
            if f == 1: line[x] = (line[x] + a) & 255
            elif f == 2: line[x] = (line[x] + b) & 255
            elif f == 3: line[x] = (line[x] + (a + b) // 2) & 255
            elif f == 4:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                line[x] = (line[x] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
        out += [tuple(line[x:x + 3]) for x in range(0, stride, bpp)]
        prev = line
    return (w, h), out

(w, h), px = pixels(sys.argv[1])
background = Counter(px).most_common(1)[0][0]
differ = sum(1 for p in px if max(abs(p[k] - background[k]) for k in range(3)) > 16)
line = (31, 119, 180)  # matplotlib's C0, the plots' lines
on_line = sum(1 for p in px if max(abs(p[k] - line[k]) for k in range(3)) <= 12)
print("screenshot: %d x %d, background %s, %.1f %% of the pixels differ from it, %d of the plots' line colour"
      % (w, h, background, 100.0 * differ / len(px), on_line))
if (w, h) != (1200, 2000):
    print("FAIL: the screenshot is %d x %d, not 1200 x 2000" % (w, h))
if differ < 0.02 * len(px):
    print("FAIL: the screenshot is blank (under 2 % of its pixels differ from the background)")
if on_line < 300:
    print("FAIL: the screenshot shows no plot (%d pixels of the line colour)" % on_line)
sys.exit(0 if (w, h) == (1200, 2000) and differ >= 0.02 * len(px) and on_line >= 300 else 1)
EOF
  fi

  # --no-render: the plots without the picture, and quickly.
  t=$SECONDS
  "$firn" report "$run" --no-render || fail "firn report --no-render: exit status $?"
  check_page "$run" skipped || exit 1
  echo "report --no-render: $((SECONDS - t)) s; the whole check: $((SECONDS - start)) s"
  ;;
*) fail "unknown case $case" ;;
esac
