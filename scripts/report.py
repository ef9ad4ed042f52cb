#!/usr/bin/python3
"""Writes a run folder's report: FOLDER/report.html, with its pictures in FOLDER/report/.

  scripts/report.py FOLDER [--no-render]

`firn report FOLDER` runs it, and `firn run ... --report` after the run (docs/output.md, "The
report"). From FOLDER/run.json and the CSV records of the run (FOLDER/*.csv, the simulation_N/
folders of a scene's further simulations, and any folder of run.json's output_dirs outside
FOLDER) the page holds:
  - the results against the paper's values (name, value, unit, paper);
  - a plot of every recorded column against the first one (time_s): one PNG per CSV,
    report/NAME.png, a subplot per column, the axes labelled with the unit the column's name
    carries (floor_fz_N: "floor fz (N)");
  - the last frame, rendered by scripts/render.py --last (pvpython, under xvfb-run when there is
    no DISPLAY), or the reason there is none ("no picture: pvpython not found", the error);
    --no-render skips it;
  - the scene's parameters (value, default, whether --set gave it) and the run's facts (version,
    commit, command line, threads and ranks, host, start and end, wall time, steps, exit status
    and reason), and the end of log.txt.
The page needs no network and no JavaScript: a small inline style, the pictures by relative path
(report/...), so the folder can be copied elsewhere and opened there. report.html is written
atomically (report.html.tmp, renamed); the PNGs of report/ are replaced on every run.

Exit status: 0 written; 1 FOLDER or FOLDER/run.json missing or unreadable, or the page could not
be written; 3 matplotlib is missing (Debian: python3-matplotlib).
"""
import argparse
import csv
import glob
import html
import json
import math
import os
import re
import shutil
import signal
import subprocess
import sys
import time
import urllib.parse

PROGRAM = "report"

# Unit atoms a column name may end in (docs/scenes.md, "Column names": the quantity, then _ and its
# unit; / became _per_, ^ was dropped, % became percent, spaces _). An atom may carry a power digit.
UNIT_ATOM = re.compile(r"^(s|ms|us|m|mm|cm|um|km|N|kN|mN|MN|J|kJ|mJ|W|kW|Pa|kPa|MPa|GPa|kg|K|rad|deg|Hz|percent)[0-9]?$")


def split_unit(column):
    """'floor_fz_N' -> ('floor fz', 'N'); 'max_speed_m_per_s' -> ('max speed', 'm/s'); 'contacts' -> ('contacts', '')."""
    tokens = column.split("_")
    best = len(tokens)  # index where the unit starts (len: no unit)
    k = len(tokens) - 1
    # Walk back over ATOM (_ATOM | _per_ATOM)*, keeping at least one token for the quantity.
    while k >= 1 and UNIT_ATOM.match(tokens[k]):
        best = k
        if k >= 2 and tokens[k - 1] == "per":
            k -= 2
        else:
            k -= 1
    if best < len(tokens) and tokens[best - 1].replace(".", "").isdigit():
        best = len(tokens)  # stress_at_20_percent: a quantity's name, not a unit
    if best < len(tokens) and tokens[best - 1] == "per":
        best = len(tokens)
    name = " ".join(tokens[:best])
    unit_tokens = tokens[best:]
    unit = ""
    for i, t in enumerate(unit_tokens):
        if t == "per":
            continue
        t = "%" if t == "percent" else t
        sep = "" if i == 0 else ("/" if unit_tokens[i - 1] == "per" else " ")
        unit += sep + t
    return name, unit


def axis_label(column):
    name, unit = split_unit(column)
    return f"{name} ({unit})" if unit else name


def fail(message):
    print(f"{PROGRAM}: {message}", file=sys.stderr)
    sys.exit(1)


def esc(x):
    return html.escape("" if x is None else str(x), quote=True)


def number_text(x, digits=6):
    if x is None:
        return ""
    if isinstance(x, bool):
        return "true" if x else "false"
    if isinstance(x, int):
        return str(x)
    if isinstance(x, float):
        if math.isnan(x) or math.isinf(x):
            return str(x)
        return f"{x:.{digits}g}"
    return str(x)


def read_record(folder):
    if not os.path.isdir(folder):
        fail(f"{folder}: no such folder (give the folder of a run: its --out)")
    path = os.path.join(folder, "run.json")
    if not os.path.isfile(path):
        fail(f"{folder}: no run.json there: not the folder of a firn run (give the run's --out)")
    try:
        with open(path, encoding="utf-8") as f:
            record = json.load(f)
    except (OSError, ValueError) as e:
        fail(f"{folder}: cannot read run.json: {e}")
    if not isinstance(record, dict):
        fail(f"{folder}: cannot read run.json: not a JSON object")
    return record


# ------------------------------------------------------------------ the records (CSV)

def record_folders(folder, record):
    """The folders holding the run's records and series: FOLDER, its simulation_N/, and the folders
    of run.json's output_dirs outside it (a scene's sim:output{dir = ...} without --out). Each as
    (path, label)."""
    folders = [(folder, "")]
    subs = [d for d in glob.glob(os.path.join(folder, "simulation_*")) if os.path.isdir(d)]
    subs.sort(key=lambda d: int(re.sub(r"\D", "", os.path.basename(d)) or 0))
    folders += [(d, os.path.basename(d)) for d in subs]
    work = record.get("working_dir") or os.getcwd()
    out = record.get("out")
    original = os.path.normpath(os.path.join(work, out)) if out else None
    for d in record.get("output_dirs") or []:
        if not isinstance(d, str):
            continue
        full = os.path.normpath(os.path.join(work, d))
        # The run's own folder where it ran (it may have been moved since): FOLDER already.
        if original and (full == original or os.path.dirname(full) == original):
            continue
        if os.path.isdir(full):
            folders.append((full, full))
    seen, unique = set(), []
    for path, label in folders:
        real = os.path.realpath(path)
        if real not in seen:
            seen.add(real)
            unique.append((path, label))
    return unique


def read_csv(path):
    with open(path, newline="", encoding="utf-8", errors="replace") as f:
        rows = list(csv.reader(f))
    if not rows:
        return [], []
    header = [h.strip() for h in rows[0]]
    columns = [[] for _ in header]
    for row in rows[1:]:
        if not row:
            continue
        for i in range(len(header)):
            try:
                columns[i].append(float(row[i]))
            except (IndexError, ValueError):
                columns[i].append(float("nan"))
    return header, columns


def png_name(label, csv_path, used):
    stem = os.path.splitext(os.path.basename(csv_path))[0]
    base = f"{label}_{stem}" if label else stem
    base = re.sub(r"[^A-Za-z0-9._-]+", "_", base).strip("_") or "record"
    name, k = base + ".png", 2
    while name in used:
        name, k = f"{base}_{k}.png", k + 1
    used.add(name)
    return name


def plot_csv(plt, header, columns, png_path, title):
    """One figure: a subplot per column against the first. Returns the number of subplots."""
    ys = list(range(1, len(header)))
    n = len(ys)
    ncols = 1 if n == 1 else 2 if n <= 4 else 3
    nrows = math.ceil(n / ncols)
    fig, axes = plt.subplots(nrows, ncols, figsize=(10, 0.6 + 2.5 * nrows), dpi=100, squeeze=False, sharex=True)
    x = columns[0]
    marker = "o" if len(x) <= 20 else None
    for k, i in enumerate(ys):
        ax = axes[k // ncols][k % ncols]
        ax.plot(x, columns[i], color="C0", linewidth=1.6, marker=marker, markersize=3)
        ax.set_ylabel(axis_label(header[i]), fontsize=9)
        ax.tick_params(labelsize=8)
        ax.grid(True, alpha=0.3)
        ax.ticklabel_format(axis="both", style="sci", scilimits=(-3, 4), useOffset=False)
        ax.yaxis.get_offset_text().set_fontsize(8)
        ax.xaxis.get_offset_text().set_fontsize(8)
        # The time axis under the lowest subplot of each column of subplots.
        if k + ncols >= n:
            ax.set_xlabel(axis_label(header[0]), fontsize=9)
            ax.xaxis.set_tick_params(labelbottom=True)
    for k in range(n, nrows * ncols):
        axes[k // ncols][k % ncols].set_visible(False)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(png_path)
    plt.close(fig)
    return n


def plots(folder, record, report_dir):
    """Plots every CSV; returns [(csv label, png relative path or None, note)]."""
    import matplotlib.pyplot as plt

    out, used = [], set()
    for path, label in record_folders(folder, record):
        for csv_path in sorted(glob.glob(os.path.join(path, "*.csv"))):
            shown = os.path.join(label, os.path.basename(csv_path)) if label else os.path.basename(csv_path)
            try:
                header, columns = read_csv(csv_path)
            except OSError as e:
                out.append((shown, None, f"cannot read it: {e}"))
                continue
            rows = len(columns[0]) if columns else 0
            if len(header) < 2:
                out.append((shown, None, "fewer than two columns: nothing to plot"))
                continue
            if rows == 0:
                out.append((shown, None, "no rows yet: nothing to plot"))
                continue
            finite = [t for t in columns[0] if math.isfinite(t)]
            span = (f"{rows} row{'s' if rows != 1 else ''}, {esc(axis_label(header[0]))} from "
                    f"{number_text(min(finite))} to {number_text(max(finite))}") if finite else f"{rows} rows"
            name = png_name(label, csv_path, used)
            try:
                plot_csv(plt, header, columns, os.path.join(report_dir, name), shown)
            except Exception as e:  # a plot that fails leaves the rest of the page
                out.append((shown, None, f"the plot failed: {e}"))
                continue
            out.append((shown, "report/" + name, f"{span}; {len(header) - 1} column{'s' if len(header) > 2 else ''}"))
    return out


# ------------------------------------------------------------------ the last frame

def has_series(path):
    return (os.path.isfile(os.path.join(path, "particles.pvd")) or os.path.isfile(os.path.join(path, "bonds.pvd"))
            or bool(glob.glob(os.path.join(path, "tool_*.pvd"))))


def stop_group(proc):
    for sig in (signal.SIGTERM, signal.SIGKILL):
        try:
            os.killpg(proc.pid, sig)
        except ProcessLookupError:
            return
        try:
            proc.wait(timeout=10)
            return
        except subprocess.TimeoutExpired:
            pass


def render_one(path, png_path, report_dir):
    """Renders the last frame of the series in `path` to png_path; returns None or why not."""
    render_py = os.path.join(os.path.dirname(os.path.abspath(__file__)), "render.py")
    if not os.path.isfile(render_py):
        return f"no picture: {render_py} is missing"
    pvpython = shutil.which("pvpython")
    if not pvpython:
        return "no picture: pvpython not found (Debian: paraview, python3-paraview)"
    print(f"{PROGRAM}: rendering the last frame of {path} (pvpython)", flush=True)
    frames = os.path.join(report_dir, "frames.tmp")
    shutil.rmtree(frames, ignore_errors=True)
    command = [pvpython, render_py, path, "--last", "--frames", frames, "--size", "1000x600"]
    if not os.environ.get("DISPLAY"):
        xvfb_run = shutil.which("xvfb-run")
        if not xvfb_run:
            return "no picture: no DISPLAY and xvfb-run not found (Debian: xvfb, xauth)"
        command = [xvfb_run, "-a", "-s", "-screen 0 1280x1024x24"] + command
    why = None
    # A fresh Xvfb under load sometimes refuses pvpython's connection ("bad X server connection",
    # as tests/scripts/xvfb_retry.sh says): up to five tries, the pause between them growing.
    for attempt in range(1, 6):
        if attempt > 1:
            print(f"{PROGRAM}: the X connection failed; rendering again (try {attempt} of 5)", flush=True)
            time.sleep(2 * (attempt - 1))
        # In a process group of its own, so that a render that hangs (or a Ctrl-C) stops all of it:
        # xvfb-run, its Xvfb and pvpython.
        proc = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                                errors="replace", stdin=subprocess.DEVNULL, start_new_session=True)
        try:
            output, _ = proc.communicate(timeout=300)
            code = proc.returncode
        except subprocess.TimeoutExpired:
            stop_group(proc)
            output, code = "render.py took more than 300 s", -1
        except BaseException:
            stop_group(proc)
            raise
        written = sorted(glob.glob(os.path.join(frames, "frame_*.png")))  # --last: the one frame
        frame = written[-1] if written else ""
        if os.path.isfile(frame) and os.path.getsize(frame) > 0:
            os.replace(frame, png_path)
            shutil.rmtree(frames, ignore_errors=True)
            return None
        output = re.sub(r"\x1b\[[0-9;]*m", "", output)  # ParaView's colours
        lines = [l.strip() for l in output.splitlines() if l.strip()]
        # The error itself ("ERR| ...", "error: ...", a Python exception), not a stack trace's end.
        errors = [l for l in lines if re.search(r"ERR\||error|Error|Exception", l)]
        shown = errors[:2] if errors else lines[-2:]
        why = "no picture: render.py failed (exit status %d): %s" % (code, " / ".join(shown) or "no output")
        if "X server" not in output and "xvfb-run" not in output:
            break
    shutil.rmtree(frames, ignore_errors=True)
    return why


def pictures(folder, record, report_dir, render):
    """[(label, png relative path or None, note)] for each folder with a VTK series."""
    found = [(p, label) for p, label in record_folders(folder, record) if has_series(p)]
    if not found:
        return [("", None, "no picture: the run wrote no particles.pvd, bonds.pvd or tool_*.pvd")]
    if not render:
        return [(label, None, "no picture: not rendered (--no-render)") for _, label in found]
    if len(found) > 1 and not found[0][1]:
        found[0] = (found[0][0], "the run's folder")
    out, used = [], set()
    for path, label in found:
        name = png_name("" if label == "the run's folder" else label, "last_frame", used)
        why = render_one(path, os.path.join(report_dir, name), report_dir)
        out.append((label, None if why else "report/" + name, why or ""))
        if why:
            print(f"{PROGRAM}: {why}", file=sys.stderr, flush=True)
    return out


# ------------------------------------------------------------------ the page

STYLE = """
body { font-family: "DejaVu Sans", "Liberation Sans", Arial, Helvetica, sans-serif; color: #222;
       background: #fff; margin: 0 auto; padding: 12px 24px 40px; max-width: 1060px; font-size: 15px;
       line-height: 1.4; }
h1 { font-size: 24px; margin: 10px 0 4px; }
h2 { font-size: 19px; margin: 26px 0 8px; padding-bottom: 3px; border-bottom: 2px solid #ccd; }
h3 { font-size: 15px; margin: 16px 0 4px; font-family: "DejaVu Sans Mono", monospace; }
table { border-collapse: collapse; margin: 4px 0 8px; }
th, td { border: 1px solid #ccc; padding: 4px 9px; text-align: left; vertical-align: top; }
th { background: #eef0f4; }
td.num { text-align: right; font-variant-numeric: tabular-nums; white-space: nowrap; }
table.facts th { width: 190px; font-weight: normal; color: #444; }
code, pre, .mono { font-family: "DejaVu Sans Mono", "Liberation Mono", monospace; font-size: 13px; }
.word { white-space: nowrap; }
pre { background: #f6f7f9; border: 1px solid #ddd; padding: 8px; overflow-x: auto; white-space: pre-wrap; }
img { max-width: 100%; height: auto; border: 1px solid #ddd; display: block; }
.status { display: inline-block; padding: 2px 10px; border-radius: 4px; color: #fff; font-weight: bold; }
.ok { background: #2e7d32; } .bad { background: #c62828; } .other { background: #8d6e00; }
.note { color: #555; margin: 2px 0 6px; }
.missing { color: #8a3b00; font-style: italic; }
.set { font-weight: bold; }
footer { margin-top: 30px; color: #777; font-size: 12px; }
"""


def status_badge(record):
    status = record.get("status") or "unknown"
    cls = "ok" if status == "finished" else "bad" if status in ("failed", "blew_up", "bad_usage") else "other"
    code = record.get("exit_status")
    text = status + (f", exit status {code}" if code is not None else "")
    return f'<span class="status {cls}">{esc(text)}</span>'


def results_table(record):
    results = record.get("results") or []
    if not results:
        return '<p class="missing">The run reported no results (firn.result).</p>'
    rows = ["<tr><th>result</th><th>value</th><th>unit</th><th>paper</th></tr>"]
    for r in results:
        value = r.get("value")
        text = r.get("value_text") if value is None and r.get("value_text") else number_text(value)
        full = repr(value) if isinstance(value, float) else text
        paper = r.get("paper")
        rows.append(f'<tr><td class="mono">{esc(r.get("name"))}</td><td class="num" title="{esc(full)}">{esc(text)}</td>'
                    f'<td>{esc(r.get("unit"))}</td><td>{esc(paper) if paper else "<span class=missing>none given</span>"}'
                    "</td></tr>")
    return "<table>" + "\n".join(rows) + "</table>"


def cell_class(x):
    """Numbers right-aligned, text (a mesh's file, a fidelity's name) as text."""
    return ' class="num"' if isinstance(x, (int, float)) and not isinstance(x, bool) else ""


def parameters_table(record):
    params = record.get("parameters") or {}
    if not params:
        return '<p class="missing">The scene declares no parameters (firn.params).</p>'
    rows = ["<tr><th>parameter</th><th>value</th><th>default</th><th>given by</th></tr>"]
    for name in sorted(params):
        p = params[name] if isinstance(params[name], dict) else {"value": params[name]}
        by = '<span class="set">--set</span>' if p.get("set") else "default"
        cells = "".join(f'<td{cell_class(p.get(key))}>{esc(number_text(p.get(key), 10))}</td>' for key in ("value", "default"))
        rows.append(f'<tr><td class="mono">{esc(name)}</td>{cells}<td>{by}</td></tr>')
    return "<table>" + "\n".join(rows) + "</table>"


def seconds_text(x):
    if not isinstance(x, (int, float)) or isinstance(x, bool):
        return ""
    if x >= 120:
        return f"{x:.0f} s ({x / 60:.1f} min)"
    return f"{x:.3g} s"


def facts_table(record, folder):
    build = record.get("build") or {}
    host = record.get("host") or {}
    build_text = ", ".join(str(x) for x in (build.get("type"), build.get("compiler"),
                                             build.get("lane_loops") and f"lane loops {build.get('lane_loops')}",
                                             build.get("options")) if x)
    host_text = ", ".join(str(x) for x in (host.get("name"), host.get("os"), host.get("machine"),
                                            host.get("cpu_model"),
                                            host.get("cpus") and f"{host.get('cpus')} CPUs") if x)
    rate = record.get("particle_steps_per_s")
    facts = [
        ("status", status_badge(record), True),
        ("reason", record.get("reason") or ("" if record.get("status") == "finished" else "none recorded"), False),
        ("scene", record.get("scene"), False),
        ("folder", os.path.abspath(folder), False),
        ("command line", command_html(record), True),
        ("working folder", record.get("working_dir"), False),
        ("resumed from", record.get("resumed_from"), False),
        ("version", record.get("version"), False),
        ("commit", record.get("commit"), False),
        ("build", build_text, False),
        ("threads / ranks", f"{record.get('threads', '?')} / {record.get('ranks', '?')}", False),
        ("host", host_text, False),
        ("process id", record.get("pid"), False),
        ("start (UTC)", record.get("start_time"), False),
        ("end (UTC)", record.get("end_time") or "not ended: still running, or killed outright", False),
        ("wall time", seconds_text(record.get("wall_s")), False),
        ("CPU time", seconds_text(record.get("cpu_s")), False),
        ("steps", record.get("steps"), False),
        ("particle-steps / s", number_text(rate, 4) if rate is not None else "", False),
        ("time step / critical", number_text(record.get("timestep_fraction"), 4), False),
        ("output folders", ", ".join(record.get("output_dirs") or []), False),
    ]
    rows = []
    for name, value, is_html in facts:
        if value is None or value == "":
            continue
        cell = value if is_html else esc(value)
        rows.append(f"<tr><th>{esc(name)}</th><td>{cell}</td></tr>")
    return '<table class="facts">' + "\n".join(rows) + "</table>"


def log_tail(folder, lines=25):
    path = os.path.join(folder, "log.txt")
    try:
        with open(path, encoding="utf-8", errors="replace") as f:
            text = f.read().splitlines()
    except OSError:
        return '<p class="missing">No log.txt.</p>'
    shown = text[-lines:]
    note = f"the last {len(shown)} of {len(text)} lines" if len(text) > lines else f"{len(text)} lines"
    return f'<p class="note">log.txt, {note}:</p><pre>{esc(chr(10).join(shown))}</pre>'


def command_html(record):
    """The command line, each word kept on one line (a browser breaks "--threads" after a hyphen)."""
    words = (record.get("command_line") or "").split(" ")
    return "<code>" + " ".join(f'<span class="word">{esc(w)}</span>' for w in words) + "</code>"


def page(folder, record, plotted, frames):
    scene = record.get("scene") or ""
    title = f"Firn run: {os.path.basename(scene) or os.path.basename(os.path.abspath(folder))}"
    summary = [status_badge(record)]
    if record.get("start_time"):
        summary.append(esc(record["start_time"].replace("T", " ").replace("Z", " UTC")))
    if record.get("wall_s") is not None:
        summary.append(esc(seconds_text(record["wall_s"]) + " wall"))
    if record.get("steps") is not None:
        summary.append(esc(f"{record['steps']} steps"))
    summary.append(esc(f"firn {record.get('version', '?')}"))
    parts = [
        "<!DOCTYPE html>", '<html lang="en">', "<head>", '<meta charset="utf-8">',
        '<meta name="viewport" content="width=device-width, initial-scale=1">',
        f"<title>{esc(title)} ({esc(record.get('status'))})</title>", f"<style>{STYLE}</style>", "</head>", "<body>",
        f"<h1>{esc(title)}</h1>",
        f'<p class="note">{" &middot; ".join(summary)}</p>',
        f'<p class="note">Folder <code>{esc(os.path.abspath(folder))}</code>; command {command_html(record)}</p>',
    ]
    reason = record.get("reason")
    if reason:
        parts.append(f'<p><b>Why it ended so:</b> {esc(reason)}</p>')
    if record.get("status") == "running":
        parts.append('<p class="missing">run.json says "running": the run has not ended, or was killed outright '
                     "(its results and end are missing).</p>")
    parts += ["<h2>Results</h2>", results_table(record)]

    parts.append("<h2>Records</h2>")
    if not plotted:
        parts.append('<p class="missing">The run recorded no CSV (sim:record).</p>')
    for shown, png, note in plotted:
        parts.append(f"<h3>{esc(shown)}</h3>")
        if png:
            parts.append(f'<p class="note">{note}</p>')
            parts.append(f'<img src="{esc(urllib.parse.quote(png))}" alt="{esc(shown)}: every column against time">')
        else:
            parts.append(f'<p class="missing">{esc(note)}</p>')

    parts.append("<h2>Last frame</h2>")
    for label, png, note in frames:
        if label:
            parts.append(f"<h3>{esc(label)}</h3>")
        if png:
            parts.append('<p class="note">Rendered by scripts/render.py --last (ParaView): particles coloured by '
                         "their speed, bonds, tools.</p>")
            parts.append(f'<img src="{esc(urllib.parse.quote(png))}" alt="the last frame of {esc(label or "the run")}">')
        else:
            parts.append(f'<p class="missing">{esc(note)}</p>')

    parts += ["<h2>Parameters</h2>", parameters_table(record),
              "<h2>Run</h2>", facts_table(record, folder),
              "<h2>Log</h2>", log_tail(folder),
              f"<footer>Written by scripts/report.py from {esc(os.path.join(os.path.abspath(folder), 'run.json'))}. "
              "See docs/output.md.</footer>", "</body>", "</html>", ""]
    return "\n".join(parts)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("folder", help="a run's folder (its --out), holding run.json")
    ap.add_argument("--no-render", action="store_true", help="do not render the last frame (pvpython)")
    a = ap.parse_args()
    folder = a.folder
    record = read_record(folder)
    try:
        import matplotlib

        matplotlib.use("Agg")  # no display needed
        import matplotlib.pyplot  # noqa: F401
    except ImportError:
        print(f"{PROGRAM}: matplotlib is not installed (Debian: python3-matplotlib)", file=sys.stderr)
        sys.exit(3)

    report_dir = os.path.join(folder, "report")
    try:
        os.makedirs(report_dir, exist_ok=True)
        for old in glob.glob(os.path.join(report_dir, "*.png")):  # an earlier report's pictures
            os.remove(old)
    except OSError as e:
        fail(f"{folder}: cannot write {report_dir}: {e}")
    plotted = plots(folder, record, report_dir)
    frames = pictures(folder, record, report_dir, not a.no_render)
    target = os.path.join(folder, "report.html")
    try:
        with open(target + ".tmp", "w", encoding="utf-8") as f:
            f.write(page(folder, record, plotted, frames))
        os.replace(target + ".tmp", target)
    except OSError as e:
        fail(f"{folder}: cannot write report.html: {e}")
    print(f"{PROGRAM}: {target}: {len([p for p in plotted if p[1]])} plot(s), "
          f"{len([p for p in frames if p[1]])} picture(s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
