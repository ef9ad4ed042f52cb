#!/usr/bin/env python3
"""Reads a Firn run's folder into Python: its record (run.json), its CSV records and its VTK
series (the .pvd of .vtp frames, or of .pvtp frames with a piece per MPI rank) into numpy.

  python3 scripts/read_results.py OUT_DIR       # what the run found: results, CSVs, frames

As a module (docs/python.md):

  import sys; sys.path.insert(0, "scripts")
  from read_results import load_run, read_csv, read_series
  run = load_run("out/default")                        # dict: run.json
  table = read_csv("out/default", "default")           # pandas DataFrame: time_s, kinetic_energy_J, ...
  for time, frame in read_series("out/default"):       # particles.pvd: [(time, arrays), ...]
      print(time, frame["points"].shape, frame["velocity"].mean(axis=0))

meshio (python3-meshio) does not read these frames: it reads VTK's UnstructuredGrid (.vtu), and
Firn writes PolyData (.vtp), which meshio 7 refuses. The frames are VTK XML with each array
inline, base64 binary, LZ4-compressed by default: this module decodes them with the standard
library (xml.etree, base64, zlib, lzma) and numpy, and python3-lz4 for LZ4 (a dependency of
python3-matplotlib). Needs python3-numpy, and python3-pandas for read_csv only.
"""
import base64
import glob
import json
import lzma
import os
import sys
import xml.etree.ElementTree as ET
import zlib

try:
    import numpy as np
except ImportError:
    if __name__ != "__main__":
        raise
    sys.exit(f"read_results.py: error: {sys.executable} has no numpy: run Debian's /usr/bin/python3 "
             "(python3-numpy, python3-pandas, python3-lz4)")

__all__ = ["ReadError", "load_run", "read_csv", "csv_names", "series_names", "read_pvd",
           "read_frame", "read_series", "speeds"]


class ReadError(Exception):
    """A file of the run folder is missing or cannot be read; the message names it."""


# VTK's type names and numpy's.
_TYPES = {"Int8": "i1", "UInt8": "u1", "Int16": "i2", "UInt16": "u2", "Int32": "i4", "UInt32": "u4",
          "Int64": "i8", "UInt64": "u8", "Float32": "f4", "Float64": "f8"}


def load_run(folder):
    """The run's record, run.json, as a dict (keys: docs/output.md)."""
    path = os.path.join(folder, "run.json")
    if not os.path.isfile(path):
        raise ReadError(f"{folder} has no run.json: not the folder of a firn run"
                        if os.path.isdir(folder) else f"{folder}: no such folder")
    try:
        with open(path) as f:
            return json.load(f)
    except (OSError, ValueError) as e:
        raise ReadError(f"cannot read {path}: {e}") from e


def csv_names(folder):
    """The CSV records in the folder, by name without .csv, sorted."""
    return sorted(os.path.basename(p)[:-4] for p in glob.glob(os.path.join(folder, "*.csv")))


def read_csv(folder, name):
    """The CSV record NAME (with or without .csv) as a pandas DataFrame. The columns carry their
    units in their names: time_s, kinetic_energy_J, floor_fz_N, stress_kPa."""
    try:
        import pandas as pd
    except ImportError as e:
        raise ReadError(f"{sys.executable} has no pandas: install python3-pandas, or run Debian's /usr/bin/python3") from e
    path = os.path.join(folder, name if name.endswith(".csv") else name + ".csv")
    try:
        return pd.read_csv(path)
    except (OSError, ValueError) as e:  # pandas' parse errors are ValueErrors
        raise ReadError(f"cannot read {path}: {e}") from e


def series_names(folder):
    """The VTK series in the folder, by the name of their .pvd: particles, bonds, tool_plate, ..."""
    return sorted(os.path.basename(p)[:-4] for p in glob.glob(os.path.join(folder, "*.pvd")))


def read_pvd(path):
    """The frames a .pvd lists: [(time, path of the .vtp or .pvtp), ...], in its order."""
    try:
        root = ET.parse(path).getroot()
        frames = [(float(d.get("timestep")), os.path.join(os.path.dirname(path), d.get("file")))
                  for d in root.iter("DataSet")]
    except (OSError, ET.ParseError, TypeError, ValueError) as e:
        raise ReadError(f"cannot read {path}: {e}") from e
    if root.get("type") != "Collection":
        raise ReadError(f"cannot read {path}: a VTK file of type {root.get('type')}, not a Collection (.pvd)")
    return frames


def _decompress(blocks, compressor, sizes):
    if compressor == "vtkLZ4DataCompressor":
        try:
            import lz4.block
        except ImportError as e:
            raise ReadError("LZ4-compressed frames need python3-lz4 (apt-get install python3-lz4)") from e
        return b"".join(lz4.block.decompress(b, uncompressed_size=n) for b, n in zip(blocks, sizes))
    if compressor == "vtkZLibDataCompressor":
        return b"".join(zlib.decompress(b) for b in blocks)
    if compressor == "vtkLZMADataCompressor":
        return b"".join(lzma.decompress(b) for b in blocks)
    raise ValueError(f"unknown compressor {compressor}")


def _array(element, header, compressor, byte_order):
    """The values of one <DataArray>, shaped (n,) or (n, components)."""
    dtype = np.dtype(_TYPES[element.get("type")]).newbyteorder("<" if byte_order == "LittleEndian" else ">")
    components = int(element.get("NumberOfComponents", "1"))
    form = element.get("format")
    text = "".join((element.text or "").split())  # (the text before any <InformationKey>)
    if form == "ascii":
        values = np.array((element.text or "").split(), dtype=dtype)
    elif form == "binary" and not compressor:
        raw = base64.b64decode(text)  # one base64 stream: the byte count, then the bytes
        count = int(np.frombuffer(raw[:header.itemsize], header)[0])
        values = np.frombuffer(raw[header.itemsize:header.itemsize + count], dtype)
    elif form == "binary":
        # The header (blocks, block size, last block's size or 0 when full, each block's
        # compressed size) is base64 on its own; the compressed blocks follow as one stream.
        first = base64.b64decode(text[:4 * -(-header.itemsize // 3)])
        blocks = int(np.frombuffer(first[:header.itemsize], header)[0])
        head_chars = 4 * -(-(3 + blocks) * header.itemsize // 3)
        head = np.frombuffer(base64.b64decode(text[:head_chars])[:(3 + blocks) * header.itemsize], header)
        block_size, last_size, compressed = int(head[1]), int(head[2]), head[3:].astype(np.int64)
        data = base64.b64decode(text[head_chars:])
        ends = np.cumsum(compressed)
        pieces = [data[e - c:e] for e, c in zip(ends, compressed)]
        sizes = [block_size] * blocks
        if blocks and last_size:
            sizes[-1] = last_size
        values = np.frombuffer(_decompress(pieces, compressor, sizes), dtype)
    else:
        raise ValueError(f"array {element.get('Name')}: format {form!r} (Firn writes binary, not appended)")
    values = values.astype(dtype.newbyteorder("="))  # native byte order, and writable
    return values.reshape(-1, components) if components > 1 else values


def _cells(section, read):
    """A <Lines> or <Polys> section's cells: (m, k) when all have k points, else a list of arrays."""
    arrays = {a.get("Name"): read(a) for a in section.iter("DataArray")}
    connectivity, offsets = arrays["connectivity"], arrays["offsets"]
    sizes = np.diff(offsets, prepend=0)
    if np.all(sizes == sizes[0]):
        return connectivity.reshape(len(sizes), int(sizes[0]))
    return np.split(connectivity, offsets[:-1])


def _read_vtp(path):
    try:
        root = ET.parse(path).getroot()
        if root.get("type") != "PolyData":
            raise ValueError(f"a VTK file of type {root.get('type')}, not PolyData")
        header = np.dtype(_TYPES[root.get("header_type", "UInt32")]).newbyteorder(
            "<" if root.get("byte_order") == "LittleEndian" else ">")
        compressor, order = root.get("compressor", ""), root.get("byte_order", "LittleEndian")

        def read(a):
            return _array(a, header, compressor, order)
        frame, n_points = {}, 0
        for piece in root.iter("Piece"):  # (Firn writes one)
            points = int(piece.get("NumberOfPoints"))
            cells = sum(int(piece.get("NumberOf" + t, "0")) for t in ("Verts", "Lines", "Strips", "Polys"))

            def counted(a, want):  # an array, checked to hold a value (a tuple) per point or cell
                values = read(a)
                if len(values) != want:
                    raise ValueError(f"array {a.get('Name')} has {len(values)} values, not {want}")
                return values
            part = {"points": counted(piece.find("Points/DataArray"), points).reshape(-1, 3)}
            for a in piece.findall("PointData/DataArray"):
                part[a.get("Name")] = counted(a, points)
            for a in piece.findall("CellData/DataArray"):
                part[("cell:" if a.get("Name") in part else "") + a.get("Name")] = counted(a, cells)
            for kind, tag in (("lines", "Lines"), ("polys", "Polys")):
                section = piece.find(tag)
                if section is not None and int(piece.get("NumberOf" + tag, "0")) > 0:
                    part[kind] = _cells(section, read)
            frame = _join([frame, part], [n_points]) if frame else part
            n_points += len(part["points"])
        if not frame:
            raise ValueError("no <Piece>")
        return frame
    except ReadError:
        raise
    except Exception as e:  # a broken file: XML, base64, a block that does not decompress, ...
        raise ReadError(f"cannot read {path}: {e}") from e


def _join(parts, offsets):
    """The pieces of a frame as one: arrays concatenated, cells' point numbers moved on."""
    frame = {}
    for key in dict.fromkeys(k for p in parts for k in p):  # (a piece without bonds has no "lines")
        if key in ("lines", "polys"):
            cells = [p[key] + o if isinstance(p[key], np.ndarray) else [c + o for c in p[key]]
                     for p, o in zip(parts, offsets) if key in p]
            if all(isinstance(c, np.ndarray) and c.shape[1:] == cells[0].shape[1:] for c in cells):
                frame[key] = np.concatenate(cells)
            else:
                frame[key] = [c for cs in cells for c in cs]
        else:
            frame[key] = np.concatenate([p[key] for p in parts if key in p])
    return frame


def read_frame(path):
    """One frame (.vtp, or .pvtp: its pieces, one per rank, joined in the order listed) as a dict
    of numpy arrays: "points" (n, 3), each point and cell array by its name ("cell:NAME" for a cell
    array whose name a point array has), and "lines" (bonds: (m, 2) point numbers) and "polys"
    (a tool's triangles: (m, 3)) when the frame has such cells."""
    if not path.endswith(".pvtp"):
        return _read_vtp(path)
    try:
        root = ET.parse(path).getroot()
        sources = [os.path.join(os.path.dirname(path), p.get("Source")) for p in root.iter("Piece")]
    except (OSError, ET.ParseError, TypeError) as e:
        raise ReadError(f"cannot read {path}: {e}") from e
    if not sources:
        raise ReadError(f"cannot read {path}: it lists no pieces")
    parts = [_read_vtp(s) for s in sources]
    offsets = np.cumsum([0] + [len(p["points"]) for p in parts[:-1]])
    return _join(parts, offsets)


def read_series(folder, name="particles"):
    """Every frame of the series NAME (NAME.pvd: particles, bonds, tool_plate, ...) as
    [(time, frame), ...], each frame a dict of numpy arrays (read_frame). All frames are read:
    for a long run, read_pvd and read_frame read one at a time."""
    path = os.path.join(folder, name + ".pvd")
    if not os.path.isfile(path):
        raise ReadError(f"{folder} has no {name}.pvd" + (f" (its series: {', '.join(series_names(folder))})"
                                                          if series_names(folder) else ""))
    return [(time, read_frame(file)) for time, file in read_pvd(path)]


def speeds(frame):
    """Each particle's speed (m/s) in a particle frame."""
    return np.linalg.norm(frame["velocity"], axis=1)


def _summary(folder):
    run = load_run(folder)
    print(f"run: {folder}: {run.get('status')} (exit status {run.get('exit_status')}), "
          f"scene {run.get('scene')}, firn {run.get('version')}, {run.get('steps')} steps, "
          f"{run.get('ranks')} rank(s) x {run.get('threads')} thread(s), {run.get('wall_s', 0):.3g} s")
    results = run.get("results", [])
    print(f"results ({len(results)}):")
    for r in results:
        value = r["value"] if r["value"] is not None else r.get("value_text", "null")
        paper = f"   (paper: {r['paper']})" if r.get("paper") is not None else ""
        print(f"  {r['name']} = {value:.6g} {r['unit']}{paper}" if isinstance(value, float)
              else f"  {r['name']} = {value} {r['unit']}{paper}")
    names = csv_names(folder)
    print(f"csv files ({len(names)}):")
    for name in names:
        table = read_csv(folder, name)
        print(f"  {name}.csv: {len(table)} rows; columns {', '.join(table.columns)}")
    series = series_names(folder)
    for name in sorted(series, key=lambda n: n != "particles"):
        frames = read_pvd(os.path.join(folder, name + ".pvd"))
        if not frames:
            print(f"{name}: 0 frames")
            continue
        missing = [f for _, f in frames if not os.path.isfile(f)]
        if missing:
            raise ReadError(f"{name}.pvd lists {len(missing)} frame(s) that are not there: {missing[0]}, ...")
        time, file = frames[-1]
        last = read_frame(file)
        pieces = " (pieces over ranks)" if file.endswith(".pvtp") else ""
        print(f"{name}: {len(frames)} frames, t = {frames[0][0]:.6g} to {time:.6g} s{pieces}")
        if name == "particles" or (name.startswith("particles") and "velocity" in last):
            v = speeds(last)
            mean, top = (f"{v.mean():.6g}", f"{v.max():.6g}") if len(v) else ("-", "-")
            print(f"  last frame (t = {time:.6g} s): {len(last['points'])} particles, "
                  f"mean speed {mean} m/s, max speed {top} m/s")
        elif "lines" in last:
            broken = int(np.count_nonzero(last["broken"])) if "broken" in last else 0
            print(f"  last frame (t = {time:.6g} s): {len(last['lines'])} bonds, {broken} broken")
        elif "polys" in last:
            print(f"  last frame (t = {time:.6g} s): {len(last['polys'])} triangles, {len(last['points'])} points")
    if "particles" not in series:
        print("particles: no particles.pvd (the scene wrote no particle frames)")


def main(argv):
    if len(argv) == 2 and argv[1] in ("-h", "--help"):
        print(__doc__)
        return 0
    if len(argv) != 2:
        print("usage: read_results.py OUT_DIR (the folder of a firn run)", file=sys.stderr)
        return 2
    try:
        _summary(argv[1])
    except ReadError as e:
        print(f"read_results.py: error: {e}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
