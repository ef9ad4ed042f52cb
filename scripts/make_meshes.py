#!/usr/bin/python3
"""Generates Firn's triangle meshes, deterministically, and checks them.

  /usr/bin/python3 scripts/make_meshes.py            # write every mesh, then check them all
  /usr/bin/python3 scripts/make_meshes.py --check    # only read back and check the files present
  /usr/bin/python3 scripts/make_meshes.py --root DIR # write under DIR instead of the repository

Standard library only (runs on a bare Debian 12 python3). The same input always gives
the same bytes: no time stamps, no randomness, and every coordinate computed with
trigonometry is rounded to 9 decimals (a picometre for the millimetre files) so that a
last-bit difference in a platform's sin/cos cannot change a file, and so that
cos(90 deg) is written as 0, not 6e-17.

Two sets of meshes:

resources/meshes/   tool meshes in MILLIMETRES, as CAD would export them (scenes load
                    them with scale = 0.001). See resources/meshes/README.md for each
                    file's frame.
tests/data/meshes/  tiny meshes in METRES for the unit tests, including broken ones on
                    purpose. See tests/data/meshes/README.md.

Conventions, all files:
  * Closed meshes are wound counter-clockwise seen from outside, so the right-hand normal
    of every triangle points out of the solid and the signed volume is positive.
  * Open (single, zero-thickness) surfaces have their normals pointing to the side the
    snow is on (into the box, towards the cylinder axis).
  * OBJ and PLY files are indexed: a shared vertex is written once. STL repeats it per
    facet by nature; it is computed once here, so every copy is bitwise identical (the
    binary STLs round each double to the same float32).
  * Floats are written with Python's repr (the shortest string that reads back to the
    same double).
  * Binary STL headers never start with "solid" (some readers would take them for ASCII).

The check (run after writing, or alone with --check) reads every file back with its own
small parsers, merges STL vertices by exact bitwise position, and for each file prints the
triangle and vertex count, the bounding box, whether the surface is closed (every edge
used by exactly two triangles, in opposite directions), the signed volume (closed) or the
area (open), and compares them with what the file is meant to be. It exits 1 on any
mismatch.
"""
import argparse
import math
import os
import struct
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
RES_DIR = os.path.join("resources", "meshes")
TEST_DIR = os.path.join("tests", "data", "meshes")
GENERATOR = "scripts/make_meshes.py"


# ----------------------------------------------------------------------------------------
# Geometry helpers
# ----------------------------------------------------------------------------------------

def sub(a, b):
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


def cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def norm(a):
    return math.sqrt(dot(a, a))


def tri_normal(p0, p1, p2):
    """Unnormalised right-hand normal (twice the area)."""
    return cross(sub(p1, p0), sub(p2, p0))


def unit(a):
    n = norm(a)
    return (a[0] / n, a[1] / n, a[2] / n) if n > 0.0 else (0.0, 0.0, 0.0)


class Mesh:
    """An indexed triangle mesh. Vertices are deduplicated by exact position.

    digits: round every coordinate to this many decimals (None: keep the double as is).
    Faces are added with an `out` vector: the direction the normal must point to (outward
    for a closed solid, towards the snow for an open surface). The triangle is flipped if
    its right-hand normal points the other way, so orientation never depends on the order
    in which a generator happens to list the corners.
    """

    def __init__(self, name, digits=9):
        self.name = name
        self.digits = digits
        self.vertices = []
        self.faces = []
        self._index = {}

    def v(self, x, y, z):
        if self.digits is not None:
            x, y, z = (round(c, self.digits) for c in (x, y, z))
        p = (x + 0.0, y + 0.0, z + 0.0)  # + 0.0 turns -0.0 into 0.0
        i = self._index.get(p)
        if i is None:
            i = len(self.vertices)
            self.vertices.append(p)
            self._index[p] = i
        return i

    def tri(self, a, b, c, out):
        va, vb, vc = self.vertices[a], self.vertices[b], self.vertices[c]
        n = tri_normal(va, vb, vc)
        d = dot(n, out)
        if abs(d) <= 1e-12 * norm(n) * norm(out):
            raise ValueError("%s: triangle %r nearly parallel to its out direction %r" % (self.name, (va, vb, vc), out))
        self.faces.append((a, b, c) if d > 0 else (a, c, b))

    def quad(self, a, b, c, d, out):
        """A planar quad a-b-c-d (corners in cyclic order) as two triangles."""
        self.tri(a, b, c, out)
        self.tri(a, c, d, out)


def box_closed(m, lo, hi):
    """Closed axis-aligned box, 8 vertices, 12 triangles, outward normals."""
    x = (lo[0], hi[0])
    y = (lo[1], hi[1])
    z = (lo[2], hi[2])
    c = [[[m.v(x[i], y[j], z[k]) for k in (0, 1)] for j in (0, 1)] for i in (0, 1)]
    for i in (0, 1):  # faces normal to x
        m.quad(c[i][0][0], c[i][1][0], c[i][1][1], c[i][0][1], (2 * i - 1, 0, 0))
    for j in (0, 1):
        m.quad(c[0][j][0], c[1][j][0], c[1][j][1], c[0][j][1], (0, 2 * j - 1, 0))
    for k in (0, 1):
        m.quad(c[0][0][k], c[1][0][k], c[1][1][k], c[0][1][k], (0, 0, 2 * k - 1))


def box_walls(m, lx, ly, z0, z1, bottom):
    """Open box of single surfaces, inner footprint lx by ly centred on the z axis, from
    z0 to z1: four side walls, plus the bottom at z0 if `bottom`. Normals point inwards
    (to the snow). No top."""
    hx, hy = lx / 2.0, ly / 2.0
    c = {(sx, sy, k): m.v(sx * hx, sy * hy, (z0, z1)[k]) for sx in (-1, 1) for sy in (-1, 1) for k in (0, 1)}
    for sx in (-1, 1):  # walls at x = -+hx, normal towards the axis
        m.quad(c[sx, -1, 0], c[sx, 1, 0], c[sx, 1, 1], c[sx, -1, 1], (-sx, 0, 0))
    for sy in (-1, 1):
        m.quad(c[-1, sy, 0], c[1, sy, 0], c[1, sy, 1], c[-1, sy, 1], (0, -sy, 0))
    if bottom:
        m.quad(c[-1, -1, 0], c[1, -1, 0], c[1, 1, 0], c[-1, 1, 0], (0, 0, 1))


def ring(m, r, z, n):
    """n vertices on the circle of radius r at height z, the first on +x, anticlockwise
    seen from +z."""
    out = []
    for k in range(n):
        a = 2.0 * math.pi * k / n
        out.append(m.v(r * math.cos(a), r * math.sin(a), z))
    return out


def polygon_area(r, n):
    """Area of the regular n-gon inscribed in the circle of radius r."""
    return 0.5 * n * r * r * math.sin(2.0 * math.pi / n)


# ----------------------------------------------------------------------------------------
# Tool meshes (millimetres)
# ----------------------------------------------------------------------------------------

PLATE_SIZE, PLATE_THICK = 60.0, 2.0

TUBE_D, TUBE_H, TUBE_N = 40.0, 30.0, 96

REPOSE_D, REPOSE_H, REPOSE_N = 50.0, 20.0, 96

# Direct shear: snow block footprint (x, y) and height, from Theile et al. (the reference
# paper); the upper frame reaches SHEAR_EXTRA above the block; the lid is SHEAR_LID_GAP
# smaller than the footprint on each side and SHEAR_LID_T thick.
SHEAR_BLOCKS = {"low": (30.0, 30.0, 27.0), "high": (30.0, 10.0, 33.0)}
SHEAR_EXTRA, SHEAR_LID_GAP, SHEAR_LID_T = 5.0, 0.5, 2.0

# Plow blade: the back (convex) skin is an arc of radius PLOW_R about (0, 0, PLOW_R),
# tangent to the ground z = 0 at the cutting edge x = 0; the working (front, concave) face
# is concentric, PLOW_T closer to the centre.
PLOW_W, PLOW_R, PLOW_T, PLOW_SPAN_DEG, PLOW_N_ARC, PLOW_N_Y = 600.0, 400.0, 5.0, 75.0, 40, 12

# Flat blade (a bulldozer or plow blade of the earth-moving references): a closed plate whose
# working face is the plane x = 0 (facing +x), the cutting edge along y at z = 0.
FLAT_BLADE_W, FLAT_BLADE_H, FLAT_BLADE_T = 600.0, 400.0, 10.0

# Toothed plate of the periodic shear cell: a sawtooth along x (teeth running along y), pitch
# TEETH_PITCH (the grain it is made for: scenes/shear_cell.lua scales it to the grain size), the
# tips at z = 0, the valleys TEETH_H below.
TEETH_PITCH, TEETH_H, TEETH_N, TEETH_W = 20.0, 10.0, 150, 1000.0

# Tyre, axis along y. Lug tops at the outer radius; the carcass (tread between lugs) is
# TYRE_LUG_H lower.
TYRE_D, TYRE_W, TYRE_TREAD_W, TYRE_SHOULDER_R, TYRE_RIM_D = 600.0, 200.0, 160.0, 20.0, 380.0
TYRE_N, TYRE_N_TREAD, TYRE_N_SHOULDER = 120, 8, 6
TYRE_LUGS, TYRE_LUG_H, TYRE_LUG_SEGMENTS = 20, 10.0, 2  # TYRE_LUGS = 0: no lugs


def make_compression_plate():
    m = Mesh("compression_plate")
    h = PLATE_SIZE / 2.0
    box_closed(m, (-h, -h, 0.0), (h, h, PLATE_THICK))
    return m


def make_confined_cylinder():
    """Open tube, no caps, normals towards the axis (the snow is inside)."""
    m = Mesh("confined_cylinder")
    r = TUBE_D / 2.0
    lo, hi = ring(m, r, 0.0, TUBE_N), ring(m, r, TUBE_H, TUBE_N)
    for k in range(TUBE_N):
        k1 = (k + 1) % TUBE_N
        a = 2.0 * math.pi * (k + 0.5) / TUBE_N
        m.quad(lo[k], lo[k1], hi[k1], hi[k], (-math.cos(a), -math.sin(a), 0.0))
    return m


def make_repose_cylinder():
    """Closed solid cylinder, top face at z = 0; caps are fans around a centre vertex."""
    m = Mesh("repose_cylinder")
    r, n = REPOSE_D / 2.0, REPOSE_N
    lo, hi = ring(m, r, -REPOSE_H, n), ring(m, r, 0.0, n)
    c_lo, c_hi = m.v(0.0, 0.0, -REPOSE_H), m.v(0.0, 0.0, 0.0)
    for k in range(n):
        k1 = (k + 1) % n
        a = 2.0 * math.pi * (k + 0.5) / n
        m.quad(lo[k], lo[k1], hi[k1], hi[k], (math.cos(a), math.sin(a), 0.0))
        m.tri(c_hi, hi[k], hi[k1], (0.0, 0.0, 1.0))
        m.tri(c_lo, lo[k], lo[k1], (0.0, 0.0, -1.0))
    return m


def make_shear(kind):
    """The three parts of the direct shear device for one snow block."""
    lx, ly, hb = SHEAR_BLOCKS[kind]
    half = hb / 2.0
    lower = Mesh("shear_%s_lower" % kind)
    box_walls(lower, lx, ly, 0.0, half, bottom=True)
    upper = Mesh("shear_%s_upper" % kind)
    box_walls(upper, lx, ly, half, hb + SHEAR_EXTRA, bottom=False)
    lid = Mesh("shear_%s_lid" % kind)
    g = SHEAR_LID_GAP
    box_closed(lid, (-lx / 2.0 + g, -ly / 2.0 + g, hb), (lx / 2.0 - g, ly / 2.0 - g, hb + SHEAR_LID_T))
    return lower, upper, lid


def make_plow_blade():
    """Closed 5 mm shell. Point at arc angle t (0 at the cutting edge), distance rho from
    the arc centre (0, y, PLOW_R): (rho sin t, y, PLOW_R - rho cos t)."""
    m = Mesh("plow_blade")
    rc, rb, rf = PLOW_R, PLOW_R, PLOW_R - PLOW_T  # centre height, back radius, front radius
    n, ny = PLOW_N_ARC, PLOW_N_Y
    span = math.radians(PLOW_SPAN_DEG)
    ts = [span * i / n for i in range(n + 1)]
    ys = [-PLOW_W / 2.0 + PLOW_W * k / ny for k in range(ny + 1)]
    F = [[m.v(rf * math.sin(t), y, rc - rf * math.cos(t)) for y in ys] for t in ts]
    B = [[m.v(rb * math.sin(t), y, rc - rb * math.cos(t)) for y in ys] for t in ts]
    for i in range(n):
        tm = 0.5 * (ts[i] + ts[i + 1])
        to_centre = (-math.sin(tm), 0.0, math.cos(tm))
        away = (math.sin(tm), 0.0, -math.cos(tm))
        for k in range(ny):
            m.quad(F[i][k], F[i + 1][k], F[i + 1][k + 1], F[i][k + 1], to_centre)  # working face
            m.quad(B[i][k], B[i + 1][k], B[i + 1][k + 1], B[i][k + 1], away)  # back
        m.quad(F[i][0], F[i + 1][0], B[i + 1][0], B[i][0], (0.0, -1.0, 0.0))  # side y = -W/2
        m.quad(F[i][ny], F[i + 1][ny], B[i + 1][ny], B[i][ny], (0.0, 1.0, 0.0))  # side y = +W/2
    for k in range(ny):
        m.quad(F[0][k], F[0][k + 1], B[0][k + 1], B[0][k], (-1.0, 0.0, 0.0))  # cutting edge face
        m.quad(F[n][k], F[n][k + 1], B[n][k + 1], B[n][k], (math.cos(span), 0.0, math.sin(span)))  # top
    return m


def make_flat_blade():
    m = Mesh("flat_blade")
    box_closed(m, (-FLAT_BLADE_T, -FLAT_BLADE_W / 2.0, 0.0), (0.0, FLAT_BLADE_W / 2.0, FLAT_BLADE_H))
    return m


def make_toothed_plate():
    """Open surface, normals up: TEETH_N teeth of pitch TEETH_PITCH centred on x = 0 (a tip at x = 0)."""
    m = Mesh("toothed_plate")
    half = TEETH_N * TEETH_PITCH / 2.0
    w = TEETH_W / 2.0
    xs = [-half + TEETH_PITCH * k / 2.0 for k in range(2 * TEETH_N + 1)]
    zs = [0.0 if k % 2 == 0 else -TEETH_H for k in range(2 * TEETH_N + 1)]
    lo = [m.v(x, -w, z) for x, z in zip(xs, zs)]
    hi = [m.v(x, w, z) for x, z in zip(xs, zs)]
    for k in range(2 * TEETH_N):
        dx, dz = xs[k + 1] - xs[k], zs[k + 1] - zs[k]
        m.quad(lo[k], lo[k + 1], hi[k + 1], hi[k], (-dz, 0.0, dx))
    return m


def plow_blade_volume():
    """Exact volume of the polygonal shell."""
    d = math.radians(PLOW_SPAN_DEG) / PLOW_N_ARC
    return PLOW_N_ARC * 0.5 * (PLOW_R ** 2 - (PLOW_R - PLOW_T) ** 2) * math.sin(d) * PLOW_W


def tyre_half_profile():
    """(y, r) points of the +y half of the carcass profile, from the tread edge to the rim:
    the shoulder arc (TYRE_N_SHOULDER segments) then the flat side wall down to the rim."""
    r_tread = TYRE_D / 2.0 - (TYRE_LUG_H if TYRE_LUGS else 0.0)
    yc, rc, rs = TYRE_TREAD_W / 2.0, r_tread - TYRE_SHOULDER_R, TYRE_SHOULDER_R
    pts = []
    for k in range(TYRE_N_SHOULDER + 1):
        a = 0.5 * math.pi * k / TYRE_N_SHOULDER
        pts.append((yc + rs * math.sin(a), rc + rs * math.cos(a)))
    pts[-1] = (yc + rs, rc)  # exact end of the arc
    pts.append((TYRE_W / 2.0, TYRE_RIM_D / 2.0))
    return r_tread, (yc, rc), pts


def tyre_is_lug(j):
    """Whether angular segment j (between stations j and j+1) carries a lug. Lugs are
    centred on the stations j = 0, pitch, 2 pitch, ...: the first one on +x, one at the
    bottom (-z) when TYRE_N / TYRE_LUGS divides TYRE_N * 3 / 4."""
    if not TYRE_LUGS:
        return False
    pitch = TYRE_N // TYRE_LUGS
    return (j + TYRE_LUG_SEGMENTS // 2) % pitch < TYRE_LUG_SEGMENTS


def make_tyre():
    """Closed tyre with lugs, axis y. Point at angle p, radius r, axial y:
    (r cos p, y, r sin p): p = 0 on +x, p = 90 deg on +z, p = 270 deg at the bottom."""
    if TYRE_LUGS and (TYRE_N % TYRE_LUGS or TYRE_LUG_SEGMENTS >= TYRE_N // TYRE_LUGS):
        raise ValueError("lugs must divide the segments and leave a groove between them")
    m = Mesh("tyre")
    n = TYRE_N
    r_tread, (yc, rc), half = tyre_half_profile()
    r_top = TYRE_D / 2.0
    ys = [-TYRE_TREAD_W / 2.0 + TYRE_TREAD_W * i / TYRE_N_TREAD for i in range(TYRE_N_TREAD + 1)]
    ang = [2.0 * math.pi * j / n for j in range(n)]

    def P(j, y, r):
        a = ang[j % n]
        return m.v(r * math.cos(a), y, r * math.sin(a))

    def e_r(a):
        return (math.cos(a), 0.0, math.sin(a))

    def e_phi(a):
        return (-math.sin(a), 0.0, math.cos(a))

    hubs = {s: m.v(0.0, s * TYRE_W / 2.0, 0.0) for s in (-1, 1)}
    for j in range(n):
        j1 = j + 1
        am = 2.0 * math.pi * (j + 0.5) / n
        lug = tyre_is_lug(j)
        # tread: the carcass between lugs, the lug top on a lug
        r = r_top if lug else r_tread
        for i in range(TYRE_N_TREAD):
            m.quad(P(j, ys[i], r), P(j, ys[i + 1], r), P(j1, ys[i + 1], r), P(j1, ys[i], r), e_r(am))
        if lug:  # lug ends, in the planes y = -+ tread half width, over the shoulders' edge
            for s in (-1, 1):
                y = s * TYRE_TREAD_W / 2.0
                m.quad(P(j, y, r_tread), P(j1, y, r_tread), P(j1, y, r_top), P(j, y, r_top), (0.0, s, 0.0))
        # lug walls at station j, radial planes: a lug starts (faces -phi) or ends (faces +phi)
        prev = tyre_is_lug(j - 1)
        if lug != prev:
            a = ang[j]
            out = tuple(-c for c in e_phi(a)) if lug else e_phi(a)
            for i in range(TYRE_N_TREAD):
                m.quad(P(j, ys[i], r_tread), P(j, ys[i + 1], r_tread), P(j, ys[i + 1], r_top),
                       P(j, ys[i], r_top), out)
        # shoulders, side walls and the hub disc, on both sides
        for s in (-1, 1):
            for k in range(len(half) - 1):
                (ya, ra), (yb, rb) = half[k], half[k + 1]
                if k < TYRE_N_SHOULDER:  # out of the shoulder arc: away from its centre
                    ym, rm = 0.5 * (ya + yb), 0.5 * (ra + rb)
                    er = e_r(am)
                    out = (er[0] * (rm - rc), s * (ym - yc), er[2] * (rm - rc))
                else:  # flat side wall
                    out = (0.0, s, 0.0)
                m.quad(P(j, s * ya, ra), P(j, s * yb, rb), P(j1, s * yb, rb), P(j1, s * ya, ra), out)
            y_rim, r_rim = half[-1]
            m.tri(hubs[s], P(j, s * y_rim, r_rim), P(j1, s * y_rim, r_rim), (0.0, s, 0.0))
    return m


def tyre_volume():
    """Exact volume of the polygonal tyre: each of the n wedges has, at axial position y,
    the cross-section between the axis and a chord at the profile radius r(y), of area
    r^2 sin(dphi) / 2; plus the lugs."""
    n = TYRE_N
    r_tread, _, half = tyre_half_profile()
    integral = TYRE_TREAD_W * r_tread ** 2  # the tread, r constant
    for (ya, ra), (yb, rb) in zip(half, half[1:]):  # + side, r linear in y on each segment
        integral += 2.0 * (yb - ya) * (ra * ra + ra * rb + rb * rb) / 3.0
    s = math.sin(2.0 * math.pi / n)
    v = n * 0.5 * s * integral
    if TYRE_LUGS:
        r_top = TYRE_D / 2.0
        v += TYRE_LUGS * TYRE_LUG_SEGMENTS * 0.5 * s * (r_top ** 2 - r_tread ** 2) * TYRE_TREAD_W
    return v


# ----------------------------------------------------------------------------------------
# Test meshes (metres)
# ----------------------------------------------------------------------------------------

def make_plate(half=0.05, name="plate"):
    """Square 2 half by 2 half in z = 0, centred on the origin, 2 triangles, normals +z."""
    m = Mesh(name, digits=None)
    a, b, c, d = m.v(-half, -half, 0.0), m.v(half, -half, 0.0), m.v(half, half, 0.0), m.v(-half, half, 0.0)
    m.faces += [(a, b, c), (a, c, d)]
    return m


def make_box():
    m = Mesh("box", digits=None)
    box_closed(m, (-0.01, -0.01, -0.01), (0.01, 0.01, 0.01))
    return m


def make_fan():
    """Same square as make_plate, 8 triangles around the centre vertex."""
    m = Mesh("fan", digits=None)
    h = 0.05
    centre = m.v(0.0, 0.0, 0.0)
    corners = {(sx, sy): m.v(sx * h, sy * h, 0.0) for (sx, sy) in ((-1, -1), (1, -1), (1, 1), (-1, 1))}
    mids = {(sx, sy): m.v(sx * h, sy * h, 0.0) for (sx, sy) in ((0, -1), (1, 0), (0, 1), (-1, 0))}
    loop = [corners[-1, -1], mids[0, -1], corners[1, -1], mids[1, 0],
            corners[1, 1], mids[0, 1], corners[-1, 1], mids[-1, 0]]  # anticlockwise from +z
    for k in range(8):
        m.faces.append((centre, loop[k], loop[(k + 1) % 8]))
    return m


def make_ridge():
    """Convex roof: ridge along y at x = 0, z = 0.01; slopes of 30 degrees down to x = -+0.05."""
    m = Mesh("ridge", digits=None)
    zr = 0.01
    ze = zr - 0.05 / math.sqrt(3.0)  # 0.05 tan(30 deg), correctly rounded everywhere
    r0, r1 = m.v(0.0, -0.05, zr), m.v(0.0, 0.05, zr)
    for s in (-1, 1):
        e0, e1 = m.v(s * 0.05, -0.05, ze), m.v(s * 0.05, 0.05, ze)
        m.quad(r0, r1, e1, e0, (s * 0.5, 0.0, math.sqrt(3.0) / 2.0))
    return m


def make_degenerate():
    """The plate plus three zero-area triangles: a repeated index, and two with collinear
    vertices (along the lower edge, and along the diagonal through the centre)."""
    m = make_plate(name="degenerate")
    a, b, c, _ = 0, 1, 2, 3
    mid = m.v(0.0, -0.05, 0.0)
    centre = m.v(0.0, 0.0, 0.0)
    m.faces += [(a, b, b), (a, mid, b), (a, centre, c)]
    return m


def make_points_only():
    m = make_plate(name="points_only")
    m.faces = []
    return m


# ----------------------------------------------------------------------------------------
# Writers
# ----------------------------------------------------------------------------------------

def _facets(m):
    for f in m.faces:
        p = [m.vertices[i] for i in f]
        yield unit(tri_normal(*p)), p


def stl_binary_bytes(m, header):
    h = header.encode("ascii")
    if len(h) > 80 or h[:5].lower() == b"solid":
        raise ValueError("bad STL header %r" % header)
    out = [h.ljust(80, b" "), struct.pack("<I", len(m.faces))]
    for n, p in _facets(m):
        out.append(struct.pack("<12fH", *n, *p[0], *p[1], *p[2], 0))
    return b"".join(out)


def stl_ascii_text(name, facets):
    lines = ["solid %s" % name]
    for n, p in facets:
        lines.append("  facet normal %r %r %r" % tuple(n))
        lines.append("    outer loop")
        for q in p:
            lines.append("      vertex %r %r %r" % tuple(q))
        lines.append("    endloop")
        lines.append("  endfacet")
    lines.append("endsolid %s" % name)
    return "\n".join(lines) + "\n"


def obj_text(m, comments):
    lines = ["# " + c for c in comments]
    lines.append("o %s" % m.name)
    lines += ["v %r %r %r" % p for p in m.vertices]
    lines += ["f %d %d %d" % (a + 1, b + 1, c + 1) for (a, b, c) in m.faces]
    return "\n".join(lines) + "\n"


def ply_ascii_text(m, comments):
    lines = ["ply", "format ascii 1.0"] + ["comment " + c for c in comments]
    lines += ["element vertex %d" % len(m.vertices), "property float x", "property float y", "property float z",
              "element face %d" % len(m.faces), "property list uchar int vertex_indices", "end_header"]
    lines += ["%r %r %r" % p for p in m.vertices]
    lines += ["3 %d %d %d" % f for f in m.faces]
    return "\n".join(lines) + "\n"


NOT_A_MESH = """\
This file is not a mesh.
It is plain English text with an .stl extension, so that the mesh loader can be tested
on a file that is neither ASCII STL nor binary STL. A loader should refuse it with a
clear message naming the file, not crash and not return an empty mesh.
"""


def outputs():
    """{relative path: bytes} for every file, in a fixed order."""
    files = {}

    def add(rel, data):
        files[rel] = data if isinstance(data, bytes) else data.encode("ascii")

    mm = "units mm; generated by %s" % GENERATOR
    add(os.path.join(RES_DIR, "compression_plate.stl"),
        stl_binary_bytes(make_compression_plate(), "Firn compression_plate, 60x60x2 mm, lower face z=0; " + GENERATOR))
    add(os.path.join(RES_DIR, "confined_cylinder.stl"),
        stl_binary_bytes(make_confined_cylinder(), "Firn confined_cylinder, open tube ID 40 H 30 mm; " + GENERATOR))
    add(os.path.join(RES_DIR, "repose_cylinder.stl"),
        stl_binary_bytes(make_repose_cylinder(), "Firn repose_cylinder, D 50 H 20 mm, top z=0; " + GENERATOR))
    for kind in ("low", "high"):
        lx, ly, hb = SHEAR_BLOCKS[kind]
        for part in make_shear(kind):
            add(os.path.join(RES_DIR, part.name + ".obj"),
                obj_text(part, ["Firn direct shear device, %s density block %g x %g x %g mm" % (kind, lx, ly, hb),
                                "part %s; %s" % (part.name, mm),
                                "origin: centre of the block footprint on the bottom of the lower box; "
                                "shear moves the upper frame along +x"]))
    add(os.path.join(RES_DIR, "plow_blade.stl"),
        stl_binary_bytes(make_plow_blade(), "Firn plow_blade R400 75deg W600 t5 mm, edge x=0 z=0, moves -x; make_meshes.py"))
    add(os.path.join(RES_DIR, "flat_blade.stl"),
        stl_binary_bytes(make_flat_blade(), "Firn flat_blade W600 H400 t10 mm, face x=0 edge z=0, moves +x; make_meshes.py"))
    add(os.path.join(RES_DIR, "toothed_plate.obj"),
        obj_text(make_toothed_plate(), ["Firn toothed plate of the periodic shear cell: %d teeth of pitch %g, %g high, "
                                        "along x, %g wide; tips at z = 0, normals +z; %s"
                                        % (TEETH_N, TEETH_PITCH, TEETH_H, TEETH_W, mm)]))
    add(os.path.join(RES_DIR, "tyre.obj"),
        obj_text(make_tyre(), ["Firn tyre: outer diameter 600 mm over the lugs, width 200 mm, rim diameter 380 mm",
                               "axis along y through the origin; %d lugs %g mm high; %s" % (TYRE_LUGS, TYRE_LUG_H, mm)]))

    m_ = "units m; generated by %s" % GENERATOR
    plate = make_plate()
    add(os.path.join(TEST_DIR, "plate.stl"), stl_ascii_text("plate", _facets(plate)))
    add(os.path.join(TEST_DIR, "plate_binary.stl"), stl_binary_bytes(plate, "Firn test plate 0.1x0.1 m, z=0, normals +z"))
    add(os.path.join(TEST_DIR, "plate.obj"), obj_text(plate, ["test plate 0.1 x 0.1 m in z = 0, normals +z; " + m_]))
    add(os.path.join(TEST_DIR, "plate.ply"), ply_ascii_text(plate, ["test plate 0.1 x 0.1 m in z = 0, normals +z",
                                                                    m_]))
    add(os.path.join(TEST_DIR, "box.stl"), stl_binary_bytes(make_box(), "Firn test box, cube [-0.01,0.01]^3 m"))
    add(os.path.join(TEST_DIR, "fan.obj"),
        obj_text(make_fan(), ["test plate 0.1 x 0.1 m as a fan of 8 triangles about the centre; " + m_]))
    add(os.path.join(TEST_DIR, "ridge.obj"),
        obj_text(make_ridge(), ["convex roof, ridge along y at z = 0.01, slopes 30 degrees down to x = -+0.05; " + m_]))
    add(os.path.join(TEST_DIR, "plate_mm.stl"),
        stl_binary_bytes(make_plate(50.0, "plate_mm"), "Firn test plate written in mm (100x100): a unit mistake"))
    add(os.path.join(TEST_DIR, "degenerate.obj"),
        obj_text(make_degenerate(), ["test plate + 3 zero-area triangles (repeated index, 2 collinear); " + m_]))
    add(os.path.join(TEST_DIR, "points_only.obj"), obj_text(make_points_only(), ["4 vertices and no faces; " + m_]))
    facets = list(_facets(plate))
    n0, p0 = facets[0]
    facets[0] = (n0, [p0[0], p0[1], (p0[2][0], p0[2][1], float("nan"))])
    add(os.path.join(TEST_DIR, "nan.stl"), stl_ascii_text("nan", facets))
    add(os.path.join(TEST_DIR, "not_a_mesh.stl"), NOT_A_MESH)
    # A 'comment' line inside the face list, as some scanners write (PLY allows comments only
    # in the header): Debian's assimp asserted on it (docs/troubleshooting.md).
    ply = ply_ascii_text(plate, ["the plate of plate.ply with a 'comment' line among its faces (not PLY): " + m_])
    last_face = ply.rindex("3 0 ")
    add(os.path.join(TEST_DIR, "comment_in_faces.ply"), ply[:last_face] + "comment second half\n" + ply[last_face:])
    return files


# ----------------------------------------------------------------------------------------
# Readers and the check
# ----------------------------------------------------------------------------------------

class NotAMesh(Exception):
    pass


def _merge(points):
    index, verts, faces = {}, [], []
    for k in range(0, len(points), 3):
        f = []
        for p in points[k:k + 3]:
            i = index.get(p)
            if i is None:
                i = index[p] = len(verts)
                verts.append(p)
            f.append(i)
        faces.append(tuple(f))
    return verts, faces


def read_stl(data):
    """-> (vertices merged by exact position, faces, stored normals, 'binary'|'ascii')."""
    if len(data) >= 84:
        (n,) = struct.unpack_from("<I", data, 80)
        if len(data) == 84 + 50 * n:
            pts, normals = [], []
            for k in range(n):
                vals = struct.unpack_from("<12f", data, 84 + 50 * k)
                normals.append(vals[0:3])
                pts += [vals[3:6], vals[6:9], vals[9:12]]
            v, f = _merge(pts)
            return v, f, normals, "binary"
    try:
        text = data.decode("ascii")
    except UnicodeDecodeError:
        raise NotAMesh("neither binary STL (size) nor ASCII text")
    tok = text.split()
    if not tok or tok[0] != "solid":
        raise NotAMesh("not binary STL (size does not match) and does not start with 'solid'")
    pts, normals = [], []
    for i, t in enumerate(tok):
        if t == "vertex":
            pts.append(tuple(float(x) for x in tok[i + 1:i + 4]))
        elif t == "normal":
            normals.append(tuple(float(x) for x in tok[i + 1:i + 4]))
    if not pts or len(pts) % 3 or len(normals) * 3 != len(pts):
        raise NotAMesh("ASCII STL without complete facets")
    v, f = _merge(pts)
    return v, f, normals, "ascii"


def read_obj(text):
    v, f = [], []
    for line in text.splitlines():
        t = line.split()
        if not t:
            continue
        if t[0] == "v":
            v.append(tuple(float(x) for x in t[1:4]))
        elif t[0] == "f":
            idx = [int(x.split("/")[0]) for x in t[1:]]
            idx = [i - 1 if i > 0 else len(v) + i for i in idx]
            for k in range(1, len(idx) - 1):
                f.append((idx[0], idx[k], idx[k + 1]))
    return v, f


def read_ply_ascii(text):
    lines = text.splitlines()
    if not lines or lines[0] != "ply" or lines[1] != "format ascii 1.0":
        raise NotAMesh("not ASCII PLY")
    counts, k = {}, 2
    while lines[k] != "end_header":
        t = lines[k].split()
        if t[0] == "element":
            counts[t[1]] = int(t[2])
        k += 1
    body = lines[k + 1:]
    if any(line.startswith("comment") for line in body):
        raise NotAMesh("a 'comment' line among the data (PLY allows comments only in the header)")
    nv, nf = counts.get("vertex", 0), counts.get("face", 0)
    v = [tuple(float(x) for x in line.split()[:3]) for line in body[:nv]]
    f = []
    for line in body[nv:nv + nf]:
        t = [int(x) for x in line.split()]
        for j in range(2, t[0]):
            f.append((t[1], t[1 + j - 1], t[1 + j]))
    return v, f


def analyse(v, f):
    """Statistics of an indexed mesh."""
    res = {"triangles": len(f), "vertices": len(set(i for t in f for i in t)) if f else len(v),
           "finite": all(math.isfinite(c) for p in v for c in p)}
    used = [p for p in ([v[i] for t in f for i in t] or v) if all(math.isfinite(c) for c in p)]
    res["bbox"] = (tuple(min(p[a] for p in used) for a in range(3)),
                   tuple(max(p[a] for p in used) for a in range(3))) if used else None
    degenerate, area, vol = 0, 0.0, 0.0
    directed = {}
    for (a, b, c) in f:
        n = tri_normal(v[a], v[b], v[c])
        if a == b or b == c or a == c or norm(n) == 0.0:
            degenerate += 1
            continue
        area += 0.5 * norm(n)
        vol += dot(v[a], cross(v[b], v[c])) / 6.0
        for e in ((a, b), (b, c), (c, a)):
            directed[e] = directed.get(e, 0) + 1
    boundary = nonmanifold = flipped = 0
    seen = set()
    for (a, b), cnt in directed.items():
        key = (min(a, b), max(a, b))
        if key in seen:
            continue
        seen.add(key)
        back = directed.get((b, a), 0)
        if cnt + back == 1:
            boundary += 1
        elif cnt + back > 2:
            nonmanifold += 1
        elif cnt != 1 or back != 1:
            flipped += 1
    res.update(degenerate=degenerate, area=area, volume=vol, boundary_edges=boundary,
               nonmanifold_edges=nonmanifold, misoriented_edges=flipped,
               closed=bool(f) and degenerate == 0 and boundary == 0 and nonmanifold == 0 and flipped == 0)
    valence = {}
    for t in f:
        for i in t:
            valence[i] = valence.get(i, 0) + 1
    res["max_valence"] = max(valence.values()) if valence else 0
    return res


def read_any(path):
    with open(path, "rb") as fh:
        data = fh.read()
    ext = os.path.splitext(path)[1].lower()
    normals = None
    if ext == ".stl":
        v, f, normals, _ = read_stl(data)
    elif ext == ".obj":
        v, f = read_obj(data.decode("ascii"))
    elif ext == ".ply":
        v, f = read_ply_ascii(data.decode("ascii"))
    else:
        raise NotAMesh("unknown extension")
    return v, f, normals, len(data)


def expectations():
    """What each file must be: triangles, closed, bbox, volume (closed) or area (open),
    and other properties. None for a file that must fail to load."""
    E = {}
    h = PLATE_SIZE / 2.0
    E[os.path.join(RES_DIR, "compression_plate.stl")] = dict(
        triangles=12, closed=True, bbox=((-h, -h, 0.0), (h, h, PLATE_THICK)), volume=PLATE_SIZE ** 2 * PLATE_THICK)
    r = TUBE_D / 2.0
    E[os.path.join(RES_DIR, "confined_cylinder.stl")] = dict(
        triangles=2 * TUBE_N, closed=False, bbox=((-r, -r, 0.0), (r, r, TUBE_H)),
        area=TUBE_N * 2.0 * r * math.sin(math.pi / TUBE_N) * TUBE_H, normals_towards_axis=True)
    r = REPOSE_D / 2.0
    E[os.path.join(RES_DIR, "repose_cylinder.stl")] = dict(
        triangles=4 * REPOSE_N, closed=True, bbox=((-r, -r, -REPOSE_H), (r, r, 0.0)),
        volume=polygon_area(r, REPOSE_N) * REPOSE_H)
    for kind, (lx, ly, hb) in SHEAR_BLOCKS.items():
        p = os.path.join(RES_DIR, "shear_%s_" % kind)
        E[p + "lower.obj"] = dict(triangles=10, vertices=8, closed=False,
                                  bbox=((-lx / 2, -ly / 2, 0.0), (lx / 2, ly / 2, hb / 2)),
                                  area=lx * ly + (lx + ly) * hb, boundary_edges=4)
        E[p + "upper.obj"] = dict(triangles=8, vertices=8, closed=False,
                                  bbox=((-lx / 2, -ly / 2, hb / 2), (lx / 2, ly / 2, hb + SHEAR_EXTRA)),
                                  area=2 * (lx + ly) * (hb / 2 + SHEAR_EXTRA), boundary_edges=8)
        g = SHEAR_LID_GAP
        E[p + "lid.obj"] = dict(triangles=12, vertices=8, closed=True,
                                bbox=((-lx / 2 + g, -ly / 2 + g, hb), (lx / 2 - g, ly / 2 - g, hb + SHEAR_LID_T)),
                                volume=(lx - 2 * g) * (ly - 2 * g) * SHEAR_LID_T)
    span = math.radians(PLOW_SPAN_DEG)
    E[os.path.join(RES_DIR, "plow_blade.stl")] = dict(
        triangles=4 * PLOW_N_ARC * PLOW_N_Y + 4 * PLOW_N_ARC + 4 * PLOW_N_Y, closed=True,
        bbox=((0.0, -PLOW_W / 2, 0.0),  # x max: the back skin's top edge; z max: the working face's
              (PLOW_R * math.sin(span), PLOW_W / 2, PLOW_R - (PLOW_R - PLOW_T) * math.cos(span))),
        volume=plow_blade_volume())
    E[os.path.join(RES_DIR, "flat_blade.stl")] = dict(
        triangles=12, vertices=8, closed=True,
        bbox=((-FLAT_BLADE_T, -FLAT_BLADE_W / 2, 0.0), (0.0, FLAT_BLADE_W / 2, FLAT_BLADE_H)),
        volume=FLAT_BLADE_T * FLAT_BLADE_W * FLAT_BLADE_H)
    half = TEETH_N * TEETH_PITCH / 2.0
    E[os.path.join(RES_DIR, "toothed_plate.obj")] = dict(
        triangles=4 * TEETH_N, vertices=2 * (2 * TEETH_N + 1), closed=False,
        bbox=((-half, -TEETH_W / 2, -TEETH_H), (half, TEETH_W / 2, 0.0)),
        area=2 * TEETH_N * math.hypot(TEETH_PITCH / 2.0, TEETH_H) * TEETH_W, boundary_edges=2 * (2 * TEETH_N) + 2)
    nt = TYRE_N * (2 * TYRE_N_TREAD + 4 * TYRE_N_SHOULDER + 4 + 2)
    if TYRE_LUGS:
        nt += TYRE_LUGS * (2 * 2 * TYRE_N_TREAD + 2 * 2 * TYRE_LUG_SEGMENTS)
    R, W = TYRE_D / 2.0, TYRE_W / 2.0
    E[os.path.join(RES_DIR, "tyre.obj")] = dict(triangles=nt, closed=True, bbox=((-R, -W, -R), (R, W, R)),
                                                volume=tyre_volume())
    plate = dict(triangles=2, vertices=4, closed=False, bbox=((-0.05, -0.05, 0.0), (0.05, 0.05, 0.0)), area=0.01,
                 normals_up=True)
    for name in ("plate.stl", "plate_binary.stl", "plate.obj", "plate.ply"):
        E[os.path.join(TEST_DIR, name)] = plate
    E[os.path.join(TEST_DIR, "box.stl")] = dict(triangles=12, vertices=8, closed=True,
                                                bbox=((-0.01,) * 3, (0.01,) * 3), volume=8e-6)
    E[os.path.join(TEST_DIR, "fan.obj")] = dict(plate, triangles=8, vertices=9, max_valence=8, boundary_edges=8)
    ze = 0.01 - 0.05 / math.sqrt(3.0)
    E[os.path.join(TEST_DIR, "ridge.obj")] = dict(triangles=4, vertices=6, closed=False,
                                                  bbox=((-0.05, -0.05, ze), (0.05, 0.05, 0.01)),
                                                  area=2 * 0.1 * 0.05 / math.cos(math.radians(30)))
    E[os.path.join(TEST_DIR, "plate_mm.stl")] = dict(plate, bbox=((-50.0, -50.0, 0.0), (50.0, 50.0, 0.0)),
                                                     area=1e4)
    E[os.path.join(TEST_DIR, "degenerate.obj")] = dict(triangles=5, closed=False, degenerate=3, area=0.01)
    E[os.path.join(TEST_DIR, "points_only.obj")] = dict(triangles=0, vertices=4, closed=False)
    E[os.path.join(TEST_DIR, "nan.stl")] = dict(triangles=2, finite=False)
    E[os.path.join(TEST_DIR, "not_a_mesh.stl")] = None
    E[os.path.join(TEST_DIR, "comment_in_faces.ply")] = None
    return E


def _close(a, b, rel=1e-6, abs_=1e-9):
    return abs(a - b) <= max(rel * max(abs(a), abs(b)), abs_)


def check(root):
    failures = []
    print("%-38s %6s %5s %5s  %-44s %6s %17s" % ("file", "bytes", "tris", "verts", "bounding box (min) (max)",
                                                 "closed", "volume | area"))
    for rel, exp in expectations().items():
        path = os.path.join(root, rel)
        if not os.path.exists(path):
            failures.append("%s: missing" % rel)
            print("%-38s missing" % rel)
            continue
        try:
            v, f, normals, size = read_any(path)
        except NotAMesh as e:
            print("%-38s %6d not a mesh: %s" % (rel, os.path.getsize(path), e))
            if exp is not None:
                failures.append("%s: %s" % (rel, e))
            continue
        if exp is None:
            failures.append("%s: read as a mesh but must not be one" % rel)
            continue
        s = analyse(v, f)
        bb = s["bbox"]
        bbs = "(%s) (%s)" % tuple(" ".join("%.6g" % c for c in corner) for corner in bb) if bb else "-"
        if s["closed"]:
            vs = "V %.9g" % s["volume"]
        else:
            vs = "A %.9g" % s["area"]
        notes = []
        if s["boundary_edges"]:
            notes.append("%d boundary edges" % s["boundary_edges"])
        if s["degenerate"]:
            notes.append("%d degenerate" % s["degenerate"])
        if not s["finite"]:
            notes.append("non-finite coordinate")
        if s["nonmanifold_edges"] or s["misoriented_edges"]:
            notes.append("%d non-manifold, %d misoriented edges" % (s["nonmanifold_edges"], s["misoriented_edges"]))
        print("%-38s %6d %5d %5d  %-44s %6s %17s  %s" % (rel, size, s["triangles"], s["vertices"], bbs,
                                                        "yes" if s["closed"] else "no", vs, "; ".join(notes)))

        def fail(msg):
            failures.append("%s: %s" % (rel, msg))

        for key in ("triangles", "vertices", "closed", "degenerate", "finite", "boundary_edges", "max_valence"):
            if key in exp and s[key] != exp[key]:
                fail("%s %r, expected %r" % (key, s[key], exp[key]))
        if exp.get("closed"):
            if s["nonmanifold_edges"] or s["misoriented_edges"] or s["boundary_edges"]:
                fail("not a closed consistently oriented surface")
            if not s["volume"] > 0:
                fail("signed volume %g is not positive" % s["volume"])
        if "volume" in exp and not _close(s["volume"], exp["volume"]):
            fail("volume %.12g, expected %.12g" % (s["volume"], exp["volume"]))
        if "area" in exp and not _close(s["area"], exp["area"]):
            fail("area %.12g, expected %.12g" % (s["area"], exp["area"]))
        if "bbox" in exp and s["finite"]:
            for got, want in zip(bb[0] + bb[1], exp["bbox"][0] + exp["bbox"][1]):
                if not _close(got, want, 1e-6, 1e-6 * max(1.0, max(abs(c) for c in bb[0] + bb[1]))):
                    fail("bounding box %r, expected %r" % (bb, exp["bbox"]))
                    break
        if s["finite"]:
            for t in f:
                n = unit(tri_normal(*(v[i] for i in t)))
                if n == (0.0, 0.0, 0.0):
                    continue
                if exp.get("normals_up") and n[2] < 1.0 - 1e-12:
                    fail("a normal is not +z: %r" % (n,))
                    break
                if exp.get("normals_towards_axis"):
                    c = [sum(v[i][a] for i in t) / 3.0 for a in range(3)]
                    if n[0] * c[0] + n[1] * c[1] >= 0.0:
                        fail("a normal points away from the axis")
                        break
        if normals is not None and s["finite"]:  # STL: stored normals agree with the winding
            for t, sn in zip(f, normals):
                n = unit(tri_normal(*(v[i] for i in t)))
                if n != (0.0, 0.0, 0.0) and dot(n, sn) < 0.9999:
                    fail("stored facet normal %r disagrees with the winding %r" % (sn, n))
                    break
    total = 0
    for name in sorted(os.listdir(os.path.join(root, RES_DIR))):
        if not name.endswith(".md"):
            total += os.path.getsize(os.path.join(root, RES_DIR, name))
    print("resources/meshes total (meshes only): %d bytes" % total)
    if total > 2 * 1024 * 1024:
        failures.append("resources/meshes is over 2 MB")
    if failures:
        print("FAILED:\n  " + "\n  ".join(failures))
        return 1
    print("all %d files as expected" % len(expectations()))
    return 0


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--check", action="store_true", help="only check the files already written")
    ap.add_argument("--no-check", action="store_true", help="write without checking")
    ap.add_argument("--root", default=ROOT, help="directory to write under (default: the repository)")
    a = ap.parse_args(argv)
    if not a.check:
        files = outputs()
        for rel, data in files.items():
            path = os.path.join(a.root, rel)
            os.makedirs(os.path.dirname(path), exist_ok=True)
            with open(path, "wb") as fh:
                fh.write(data)
        print("wrote %d files under %s" % (len(files), a.root))
        if a.no_check:
            return 0
    return check(a.root)


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
