"""Checks that ParaView itself reads a Firn particle or bond series, and renders it.

Usage (rendering needs an X server, so run it under Xvfb):
  xvfb-run -a -s "-screen 0 1280x1024x24" pvpython paraview_check.py PVD EXPECTED_POINTS ARRAY1,ARRAY2,... OUT.png

Expected arrays may be point or cell arrays. A series of lines (bonds) is drawn as
lines coloured by its "broken" array, a tool (a surface with a "pressure" array)
as its surface coloured by pressure, particles as spheres.
Prints "points: N", "arrays: a,b,c" and "png bytes: N". Exits 1 if the point
count at the last timestep differs or an expected array is missing: ParaView
itself exits 0 with 0 points on a file it cannot parse, so the counts are the check.
"""
import os
import sys

from paraview.simple import (ColorBy, GetActiveViewOrCreate, Glyph, OpenDataFile, Render, ResetCamera,
                             SaveScreenshot, Show)


def main(argv):
    if len(argv) != 5:
        print(__doc__, file=sys.stderr)
        return 2
    pvd, expected_points, png = argv[1], int(argv[2]), argv[4]
    expected_arrays = [a for a in argv[3].split(",") if a]

    if not os.path.isfile(pvd):
        print("error: no such file:", pvd)
        return 1
    reader = OpenDataFile(pvd)
    if reader is None:
        print("error: ParaView cannot open", pvd)
        return 1
    times = list(reader.TimestepValues) if reader.TimestepValues else [0.0]
    last = times[-1]
    reader.UpdatePipeline(time=last)
    points = reader.GetDataInformation().GetNumberOfPoints()
    arrays = sorted(set(reader.PointData.keys()) | set(reader.CellData.keys()))
    lines = "broken" in reader.CellData.keys()  # a bond series: lines with a broken flag
    surface = "pressure" in reader.CellData.keys()  # a tool series: triangles
    print("timesteps:", times)
    print("points:", points)
    print("arrays:", ",".join(arrays))

    ok = True
    if points != expected_points:
        print("error: expected", expected_points, "points")
        ok = False
    missing = [a for a in expected_arrays if a not in arrays]
    if missing:
        print("error: missing arrays:", ",".join(missing))
        ok = False
    if not ok:
        return 1

    view = GetActiveViewOrCreate("RenderView")
    view.ViewSize = [800, 600]
    view.ViewTime = last
    if lines:
        display = Show(reader, view)
        if "broken" in arrays:
            ColorBy(display, ("CELLS", "broken"))
    elif surface:
        display = Show(reader, view)
        ColorBy(display, ("CELLS", "pressure"))
    else:
        glyph = Glyph(Input=reader, GlyphType="Sphere")
        if "radius" in arrays:
            glyph.ScaleArray = ["POINTS", "radius"]
            glyph.ScaleFactor = 2.0  # the sphere source has radius 0.5: scale by diameter
        glyph.OrientationArray = ["POINTS", "No orientation array"]
        glyph.GlyphMode = "All Points"
        glyph.UpdatePipeline(time=last)
        display = Show(glyph, view)
        if "velocity" in arrays:
            ColorBy(display, ("POINTS", "velocity", "Magnitude"))
    if display.ColorArrayName[1]:
        display.RescaleTransferFunctionToDataRange(True)
        display.SetScalarBarVisibility(view, True)
    ResetCamera(view)
    Render(view)
    SaveScreenshot(png, view, ImageResolution=[800, 600])
    size = os.path.getsize(png) if os.path.exists(png) else 0
    print("png bytes:", size)
    return 0 if size > 0 else 1


if __name__ == "__main__":
    code = main(sys.argv)
    # Only exit explicitly on failure: under pvpython 5.11 + Xvfb, sys.exit(0) after
    # rendering makes teardown fail (X error GLXBadContext) with exit status 1.
    if code:
        sys.exit(code)
