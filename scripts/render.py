"""Renders a Firn run with ParaView: every series of its output folder, as PNG frames and a movie.

Usage (pvpython needs an X server for rendering: run it under Xvfb):
  xvfb-run -a -s "-screen 0 1280x1024x24" pvpython scripts/render.py OUT_DIR [--color ARRAY]
      [--frames DIR] [--size 1280x720] [--every N] [--last] [--view oblique|side] [--zoom F]
      [--series particles,bonds,tools,walls]

Particles (particles.pvd) are drawn as spheres of their radius coloured by --color (a point array:
velocity, force, intact_bonds, ...; default velocity), bonds (bonds.pvd) as lines red where broken,
tools (tool_*.pvd) as surfaces coloured by their pressure, walls (walls.pvd: planes and cylinders)
as pale translucent surfaces. Frames go to OUT_DIR/frames/frame_NNNNNN.png, NNNNNN the output frame
they show (particles_NNNNNN.vtp; every N-th with --every N, --last the last one only); with ffmpeg
on the PATH they are joined into OUT_DIR/frames/movie.mp4. The view frames the particles of the first frame (not the tools); the simulated time is
written in the upper left, a ruler of a round length (labelled) lies along the particles' front
bottom edge, the colour bars carry units, broken bonds are a category. --view side looks along +y (the x-z plane: a periodic strip's
section, as in scenes/blade.lua); the default is an oblique view from the front-left. --series draws
only the series named (the bonds alone show where a sample broke); the view then frames the first one. Prints "frames: N" and "movie: PATH" (or "movie: none (no ffmpeg)").
"""
import argparse
import glob
import math
import os
import shutil
import subprocess
import sys

from paraview.simple import (ColorBy, GetActiveCamera, GetActiveViewOrCreate, GetAnimationScene, GetColorTransferFunction,
                             GetScalarBar, Glyph, OpenDataFile, Render, ResetCamera, Ruler, SaveScreenshot, Show, Text)

# Units of the arrays Firn writes (docs/output.md), for the colour bars' titles.
UNITS = {"velocity": "m/s", "angular_velocity": "rad/s", "force": "N", "torque": "N m", "radius": "m",
         "pressure": "Pa", "intact_bonds": "-", "broken_bonds": "-"}


def bar_title(view, array, magnitude):
    bar = GetScalarBar(GetColorTransferFunction(array), view)
    bar.Title = "%s (%s)" % ("|%s|" % array if magnitude else array, UNITS.get(array, "?"))
    bar.ComponentTitle = ""


def parse(argv):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("out_dir")
    ap.add_argument("--color", default="velocity")
    ap.add_argument("--frames")
    ap.add_argument("--size", default="1280x720")
    ap.add_argument("--every", type=int, default=1)
    ap.add_argument("--last", action="store_true")
    ap.add_argument("--view", choices=("oblique", "side"), default="oblique")
    ap.add_argument("--zoom", type=float, default=1.0, help="closer than the fitted view by this factor")
    ap.add_argument("--series", default="particles,bonds,tools,walls",
                    help="the series to draw, of particles, bonds, tools, walls (default: all there are)")
    return ap.parse_args(argv)


def show_particles(pvd, view, color):
    reader = OpenDataFile(pvd)
    glyph = Glyph(Input=reader, GlyphType="Sphere")
    if "radius" in reader.PointData.keys():
        glyph.ScaleArray = ["POINTS", "radius"]
        glyph.ScaleFactor = 2.0  # the sphere source has radius 0.5: scale by the diameter
    glyph.OrientationArray = ["POINTS", "No orientation array"]
    glyph.GlyphMode = "All Points"
    display = Show(glyph, view)
    if color in reader.PointData.keys():
        vector = reader.PointData[color].GetNumberOfComponents() > 1
        ColorBy(display, ("POINTS", color, "Magnitude") if vector else ("POINTS", color))
        display.SetScalarBarVisibility(view, True)
        bar_title(view, color, vector)
    return reader, display


def show_bonds(pvd, view):
    reader = OpenDataFile(pvd)
    display = Show(reader, view)
    ColorBy(display, ("CELLS", "broken"))
    # A flag, not a quantity: two categories, intact grey and broken red, with a legend.
    lut = GetColorTransferFunction("broken")
    lut.InterpretValuesAsCategories = 1
    lut.Annotations = ["0", "intact bond", "1", "broken bond"]
    lut.IndexedColors = [0.3, 0.3, 0.3, 0.9, 0.1, 0.1]
    display.SetScalarBarVisibility(view, True)
    GetScalarBar(lut, view).Title = ""
    return reader, None  # fixed colours: not rescaled


def round_length(target):
    """The largest of 1, 2 and 5 x 10^k not above target (> 0)."""
    k = math.floor(math.log10(target))
    return max(m * 10.0 ** k for m in (1, 2, 5) if m * 10.0 ** k <= target * (1 + 1e-9))


def length_text(length):
    if length >= 1.0:
        return "%g m" % length
    return "%g mm" % round(length * 1e3, 9) if length >= 1e-3 else "%g um" % round(length * 1e6, 9)


def show_scale_bar(view, bounds):
    """A ruler of a round length, about a quarter of the particles' width, along the front bottom
    edge of the particles of the first frame, labelled with its length."""
    width = bounds[1] - bounds[0]
    if not width > 0:
        return
    length = round_length(0.25 * width)
    ruler = Ruler(Point1=[bounds[0], bounds[2], bounds[4]], Point2=[bounds[0] + length, bounds[2], bounds[4]])
    display = Show(ruler, view)
    display.LabelFormat = length_text(length).replace("%", "%%")  # a fixed label: no number format in it
    display.Graduation = length
    display.NumberOfTicks = 2
    display.Color = [1.0, 1.0, 1.0]
    display.AxisColor = [1.0, 1.0, 1.0]
    display.AxisLineWidth = 3.0
    display.FontSize = 14


def show_walls(pvd, view):
    reader = OpenDataFile(pvd)
    display = Show(reader, view)
    display.ColorArrayName = [None, ""]  # one colour, not the force
    display.DiffuseColor = [0.85, 0.85, 0.8]
    display.AmbientColor = [0.85, 0.85, 0.8]
    display.Opacity = 0.25  # a mould around a sample or a lid above it must not hide the snow
    return reader, None


def show_tool(pvd, view):
    reader = OpenDataFile(pvd)
    display = Show(reader, view)
    display.Opacity = 0.6  # the snow behind a tool stays visible
    ColorBy(display, ("CELLS", "pressure"))
    bar_title(view, "pressure", False)
    GetScalarBar(GetColorTransferFunction("pressure"), view).WindowLocation = "Upper Left Corner"
    return reader, display


def main(argv):
    a = parse(argv)
    out = os.path.abspath(a.out_dir)
    frames_dir = os.path.abspath(a.frames) if a.frames else os.path.join(out, "frames")
    width, height = (int(x) for x in a.size.split("x"))
    view = GetActiveViewOrCreate("RenderView")
    view.ViewSize = [width, height]
    series = set(a.series.split(","))
    unknown = series - {"particles", "bonds", "tools", "walls"}
    if unknown:
        print("error: --series: unknown series %s (known: particles, bonds, tools, walls)" % ", ".join(sorted(unknown)))
        return 2
    shown = []  # (reader, display to rescale or None)
    if "particles" in series and os.path.isfile(os.path.join(out, "particles.pvd")):
        shown.append(show_particles(os.path.join(out, "particles.pvd"), view, a.color))
    if "bonds" in series and os.path.isfile(os.path.join(out, "bonds.pvd")):
        shown.append(show_bonds(os.path.join(out, "bonds.pvd"), view))
    for tool in sorted(glob.glob(os.path.join(out, "tool_*.pvd"))) if "tools" in series else []:
        shown.append(show_tool(tool, view))
    if "walls" in series and os.path.isfile(os.path.join(out, "walls.pvd")):
        shown.append(show_walls(os.path.join(out, "walls.pvd"), view))
    if not shown:
        print("error: none of the series asked for (%s) in %s" % (a.series, out))
        return 1
    # Every series is written at the same output times: frame k of the run is time k of the union.
    all_times = sorted({t for r, _ in shown for t in (r.TimestepValues or [0.0])})
    numbers = list(range(len(all_times)))
    numbers = numbers[-1:] if a.last else numbers[::max(1, a.every)]
    times = [all_times[k] for k in numbers]
    for old in glob.glob(os.path.join(frames_dir, "frame_*.png")):  # an earlier render's frames
        os.remove(old)
    os.makedirs(frames_dir, exist_ok=True)
    scene = GetAnimationScene()
    scene.UpdateAnimationUsingDataTimeSteps()
    # An oblique view from the front-left, or the side (along +y), z up; ResetCamera keeps the
    # direction and fits the scene.
    view.CameraFocalPoint = [0.0, 0.0, 0.0]
    view.CameraPosition = [-1.0, -1.6, 0.9] if a.view == "oblique" else [0.0, -1.0, 0.0]
    view.CameraViewUp = [0.0, 0.0, 1.0]
    ResetCamera(view)
    clock = Text()
    clock_display = Show(clock, view)
    clock_display.WindowLocation = "Upper Center"
    clock_display.FontSize = 14
    particles = shown[0][0]  # the particles, or the first series drawn: what the view frames
    for k, t in enumerate(times):
        view.ViewTime = t
        scene.AnimationTime = t
        clock.Text = "t = %.4g s" % t
        for _, display in shown:  # colours over this frame's range (the first frame is often all zero)
            if display is not None and display.ColorArrayName[1]:
                display.RescaleTransferFunctionToDataRange(False, True)
        Render(view)
        if k == 0:
            # Frame the particles, not the largest tool (a plate or a blade far wider than the snow).
            bounds = particles.GetDataInformation().GetBounds() if particles is not None else None
            if bounds and bounds[1] >= bounds[0]:
                pad = 0.05 * max(bounds[1] - bounds[0], bounds[3] - bounds[2], bounds[5] - bounds[4])
                view.ResetCamera(bounds[0] - pad, bounds[1] + pad, bounds[2] - pad, bounds[3] + pad,
                                 bounds[4] - pad, bounds[5] + pad)
                show_scale_bar(view, bounds)
                Render(view)
                if a.view == "side":
                    # ResetCamera fits the box's bounding sphere into the view's height; seen from
                    # the side only its x and z extents show: zoom until the longer one fills the view.
                    ex, ez = bounds[1] - bounds[0] + 2 * pad, bounds[5] - bounds[4] + 2 * pad
                    diameter = math.sqrt(ex ** 2 + (bounds[3] - bounds[2] + 2 * pad) ** 2 + ez ** 2)
                    GetActiveCamera().Zoom(0.9 * min(diameter / ez, diameter * width / height / ex))
            else:
                ResetCamera(view)
            GetActiveCamera().Zoom(a.zoom)
        SaveScreenshot(os.path.join(frames_dir, "frame_%06d.png" % numbers[k]), view, ImageResolution=[width, height])
    print("frames:", len(times))
    ffmpeg = shutil.which("ffmpeg")
    if ffmpeg and len(times) > 1:
        movie = os.path.join(frames_dir, "movie.mp4")
        subprocess.run([ffmpeg, "-y", "-loglevel", "error", "-framerate", "10", "-pattern_type", "glob", "-i",
                        os.path.join(frames_dir, "frame_*.png"), "-pix_fmt", "yuv420p",
                        "-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2", movie], check=True)
        print("movie:", movie)
    else:
        print("movie: none (%s)" % ("no ffmpeg" if not ffmpeg else "one frame"))
    return 0


if __name__ == "__main__":
    code = main(sys.argv[1:])
    # Exit explicitly only on failure: under pvpython 5.11 + Xvfb, sys.exit(0) after rendering
    # makes teardown fail (X error GLXBadContext) with exit status 1 (as in paraview_check.py).
    if code:
        sys.exit(code)
