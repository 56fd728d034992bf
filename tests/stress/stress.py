#!/usr/bin/env python3
"""The numerical stress suite: scenes that stress the renderer's arithmetic (far from the origin,
tiny and huge objects, grazing rays, rays leaving surfaces, coincident CSG faces, degenerate
polygons and triangles, near-singular transformations, total internal reflection deep in the ray
tree), each rendered by sfftrace with --check-finite (a NaN or infinite pixel fails it) and
checked for a concrete property: the same picture as a reference rendering within a stated
tolerance, hits and misses where geometry says, or counts of rays.

  stress.py --bin build/sfftrace --case far_+9000     run one case (CTest runs each on its own)
  stress.py --bin build/sfftrace                      run every case
  stress.py --list                                    the case names
  stress.py --bin build/sfftrace --keep DIR           keep every scene (.sff) and picture in DIR

Pictures are compared as 8-bit values (PPM): "over" counts the pixels where some channel
differs by more than 5/256 (about 0.02, the reference comparisons' idiff -fail)."""
import argparse, math, os, re, subprocess, sys, tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
FONT_DIR = os.path.join(os.path.dirname(HERE), 'data', 'text3d')
W, H = 160, 120


def num(v):
    v = float(v)
    if v == int(v) and abs(v) < 1e15:
        return str(int(v))
    return repr(v)


class Xf:
    """A similarity of the whole scene: p -> s * p + o (lengths scale by s)."""

    def __init__(self, s=1.0, o=(0.0, 0.0, 0.0)):
        self.s, self.o = float(s), tuple(float(c) for c in o)

    def p(self, p):
        return ' '.join(num(self.s * c + o) for c, o in zip(p, self.o))

    def l(self, v):
        return num(self.s * v)


class Scene:
    """SFF text written through a similarity: points move, lengths scale, directions stay."""

    def __init__(self, xf=None, eye=(0, 6, 12), look=(0, 0.5, 0), up=(0, 1, 0), angles=(28, 21.8),
                 background=(0.2, 0.3, 0.4), ambient=(0.1, 0.1, 0.1)):
        self.xf = xf or Xf()
        self.camera = (eye, look, up, angles)
        self.background, self.ambient = background, ambient
        self.lights, self.surfaces, self.objects, self.textures = [], [], [], []
        self.count = 0  # scene objects so far (sff.md §7: what a transformation's objref counts)

    def add(self, record):
        self.objects.append(record)
        self.count += 1
        return self.count

    def light(self, pos, rgb):
        self.lights.append(f'1 {self.xf.p(pos)} {" ".join(num(c) for c in rgb)}')

    def surface(self, text):
        self.surfaces.append(text)
        return len(self.surfaces)

    def sphere(self, surf, c, r, refr=1):
        return self.add(f'1 {surf} {num(refr)} {self.xf.p(c)} {self.xf.l(r)}')

    def box(self, surf, c, half, refr=1):
        return self.add(f'2 {surf} {num(refr)} {self.xf.p(c)} '
                            + ' '.join(self.xf.l(h) for h in half))

    def cone(self, surf, base, rb, apex, ra, refr=1):
        return self.add(f'4 {surf} {num(refr)} {self.xf.p(base)} {self.xf.l(rb)} '
                            f'{self.xf.p(apex)} {self.xf.l(ra)}')

    def polygons(self, surf, polys, verts, refr=1):
        return self.add(f'5 {surf} {num(refr)} 0 0 0 1 1 1 -\n'
                            + '\n'.join(' '.join(str(i) for i in [len(p)] + list(p)) for p in polys)
                            + '\n\n' + '\n'.join(self.xf.p(v) for v in verts) + '\n')

    def triangles(self, surf, tris, refr=1):
        """tris: ((p0, n0), (p1, n1), (p2, n2)) each."""
        return self.add(f'6 {surf} {num(refr)} 0 0 0 1 1 1 -\n' + '\n'.join(
            ' '.join(f'{self.xf.p(p)} {" ".join(num(c) for c in n)}' for p, n in t) for t in tris)
            + '\n')

    def patches(self, surf, patches, verts, refr=1):
        return self.add(f'3 {surf} {num(refr)} 0 0 0 1 1 1 -\n'
                            + '\n'.join(' '.join(str(i) for i in p) for p in patches)
                            + '\n\n' + '\n'.join(self.xf.p(v) for v in verts) + '\n')

    def text(self, surf, at, string, scale, refr=1):
        return self.add(
            f'7 {surf} {num(refr)} -\nspacing 0.2\norientation 1 0 0 0 1 0 0 0 -1\n'
            f'scale {" ".join(self.xf.l(v) for v in scale)}\n'
            f'font {os.path.join(FONT_DIR, "test.ppf")}\nencoding {os.path.join(FONT_DIR, "test.ppe")}\n'
            f'at {self.xf.p(at)} "{string}"\n')

    def csg(self, op, left, right, surf=0, refr=0):
        """op: 0 union, 1 difference, 2 intersection; left and right add their objects."""
        number = self.add(f'66 0 {surf} {num(refr)} {op}')
        left()
        self.objects.append('66 1')
        right()
        self.objects.append('66 2')
        return number

    def texture(self, kind, obj, scale, shift, params):
        """A record of the Textures section on scene object `obj`: texture space maps to the
        world by p -> scale * p + shift, moved and scaled with the scene."""
        k, t = self.xf.l(scale), self.xf.p(shift).split()
        m = [[k, '0', '0', t[0]], ['0', k, '0', t[1]], ['0', '0', k, t[2]], ['0', '0', '0', '1']]
        self.textures.append(f'{kind} {obj} ' + ' '.join(v for row in m for v in row)
                             + f' {params}')

    def transform(self, m, obj=0):
        """A record 65 on scene object `obj` (0: the last one): m is 4x4, row-major, p' = M p."""
        self.objects.append(f'65 {obj} ' + ' '.join(num(v) for row in m for v in row))

    def sff(self, title='stress'):
        eye, look, up, angles = self.camera
        lines = [title, self.xf.p(eye), self.xf.p(look), ' '.join(num(c) for c in up),
                 ' '.join(num(a) for a in angles), 'Colors',
                 ' '.join(num(c) for c in self.background), ' '.join(num(c) for c in self.ambient),
                 'Lights'] + self.lights + ['', 'Surfaces'] + self.surfaces + ['', 'Objects']
        lines += self.objects + (['', 'Textures'] + self.textures if self.textures else [])
        return '\n'.join(lines) + '\n'


# ---- the scenes ----------------------------------------------------------------------------

RED = '1 0.9 0.3 0.2 0.8 0.8 0.8 0.3 0.3 0.3 40 0.2 0 0 0'
FLOOR = '1 0.8 0.8 0.8 0.7 0.7 0.7 0.25 0.25 0.25 30 0 0 0 0'
STRAUSS = '2 0.3 0.6 0.9 0.5 0.5 0.5 0.4 0.4 0.4 0 0 0'
GOLD = '2 0.9 0.6 0.2 0.6 0.6 0.6 0.6 0.6 0.6 0 0 0'
GLASS = '1 0.9 0.95 0.9 0.1 0.1 0.1 0.2 0.2 0.2 100 0 0.8 0.8 0.8'
SLATE = '1 0.25 0.3 0.35 0.7 0.7 0.7 0.25 0.25 0.25 30 0 0 0 0'


def floor_quad(scene, surf, half=8.0, y=0.0):
    scene.polygons(surf, [(1, 2, 3, 4)],
                   [(-half, y, -half), (-half, y, half), (half, y, half), (half, y, -half)])


def huge_floor(scene, surf, kind, radius=50000.0):
    """A floor of `kind` whose top is the plane y = 0, of half-size or radius `radius`: a square
    polygon, or a sphere, box or cylinder below the plane. Returns whether it knew `kind`."""
    if kind == 'polygon':
        floor_quad(scene, surf, half=radius)
    elif kind == 'sphere':
        scene.sphere(surf, (0, -radius, 0), radius)
    elif kind == 'box':
        scene.box(surf, (0, -radius, 0), (radius, radius, radius))
    elif kind == 'cylinder':
        scene.cone(surf, (-radius, -radius, 0), radius, (radius, -radius, 0), radius)
    else:
        return False
    return True


def dome_patch(center, size, height):
    """One patch of 12 points on a sphere cap: corners at +-size/2, tangent points at +-1.5 size."""
    r = 3.0
    verts = []
    for gx, gz in [(-0.5, -1.5), (0.5, -1.5), (-1.5, -0.5), (-0.5, -0.5), (0.5, -0.5), (1.5, -0.5),
                   (-1.5, 0.5), (-0.5, 0.5), (0.5, 0.5), (1.5, 0.5), (-0.5, 1.5), (0.5, 1.5)]:
        y = math.sqrt(r * r - gx * gx - gz * gz) - math.sqrt(r * r - 4.5)
        verts.append((center[0] + gx * size, center[1] + y * height, center[2] + gz * size))
    return [tuple(range(1, 13))], verts


def octahedron(center, r, halves=(1, -1)):
    """Eight triangles (halves=(1,): the upper four) with vertex normals pointing away from the
    centre: a smooth blob."""
    tris = []
    for sx in (1, -1):
        for sy in halves:
            for sz in (1, -1):
                a, b, c = (sx, 0, 0), (0, sy, 0), (0, 0, sz)
                if sx * sy * sz < 0:
                    b, c = c, b
                tris.append(tuple((tuple(center[i] + r * v[i] for i in range(3)), v)
                                  for v in (a, b, c)))
    return tris


def all_primitives(xf=None):
    """Every primitive, two lights with shadows, a reflective floor and a glass sphere."""
    s = Scene(xf)
    s.light((5, 10, 6), (1, 1, 1))
    s.light((-6, 8, 3), (0.6, 0.6, 0.6))
    red, floor, blue, gold, glass = (s.surface(t) for t in (RED, FLOOR, STRAUSS, GOLD, GLASS))
    floor_quad(s, floor)
    s.sphere(red, (-2.6, 1, -0.5), 1)
    s.sphere(glass, (0.6, 0.7, 2.6), 0.7, refr=1.5)
    s.box(blue, (2.6, 0.75, -1.2), (0.75, 0.75, 0.75))
    s.cone(gold, (0.4, 0, -2.8), 0.8, (0.4, 2, -2.8), 0.2)
    s.cone(red, (3.6, 0, 2), 0.4, (3.6, 1.6, 2), 0.4)
    s.triangles(gold, octahedron((-1.2, 1.0, -3.4), 0.9))
    s.patches(gold, *dome_patch((-3.8, 0.0, 1.8), 0.8, 1.0))
    s.csg(1, lambda: s.box(blue, (1.6, 0.6, 0.6), (0.6, 0.6, 0.6)),
          lambda: s.sphere(red, (1.6, 1.2, 0.6), 0.75))
    s.text(gold, (-1.6, 0.0, 4.6), 'AB', (0.7, 0.7, 0.3))
    return s


def checker_far_edge(xf=None, boundary=0.0, cell=1.0):
    """A checker floor (unit cells) to z = -12, where the gaze meets it: the centre row of
    corner rays runs along the floor's far edge and a cell boundary, a tie that the hit points'
    rounding decides (`boundary` moves the cells along z off it). Shadows, a glass sphere over
    the checker and a marble ball. Every coordinate and texture matrix is a whole or dyadic
    number, so that a move by whole units changes no number relative to the eye and no texture
    point."""
    s = Scene(xf, eye=(0, 2, 12), look=(0, 1, 0))
    s.light((5, 10, 6), (1, 1, 1))
    s.light((-6, 8, 3), (0.6, 0.6, 0.6))
    red, floor, slate, glass, blue = (s.surface(t) for t in (RED, FLOOR, SLATE, GLASS, STRAUSS))
    floor_quad(s, floor, half=12.0)
    ball = s.sphere(red, (-2, 1, -2), 1)
    s.sphere(glass, (1.5, 0.75, 1.5), 0.75, refr=1.5)
    s.box(blue, (2.5, 0.5, -3.5), (0.5, 0.5, 0.5))
    s.texture(1, 1, cell, (0, 0.5, boundary), str(slate))  # the floor mid-cell in y
    s.texture(4, ball, 0.5, (0, 0, 0), '-')
    return s


# ---- rendering and comparing ------------------------------------------------------------------

class Image:
    def __init__(self, w, h, data):
        self.w, self.h, self.data = w, h, data

    def px(self, x, y):
        i = 3 * (y * self.w + x)
        return self.data[i:i + 3]


def read_ppm(path):
    data = open(path, 'rb').read()
    m = re.match(rb'P6\s+(\d+)\s+(\d+)\s+255\s', data)
    assert m, f'{path}: not a P6 PPM'
    w, h = int(m.group(1)), int(m.group(2))
    return Image(w, h, data[m.end():m.end() + 3 * w * h])


def read_mask(path):
    """The background mask: per pixel the share of its samples that missed everything (0..1).
    Bytes are round(256 share) clamped to 255, so 255 is read as 1 (every sample missed)."""
    data = open(path, 'rb').read()
    w, h = data[0] | data[1] << 8, data[2] | data[3] << 8
    return [1.0 if b == 255 else b / 256.0 for b in data[4:4 + w * h]]


class Failure(Exception):
    pass


def check(condition, message):
    if not condition:
        raise Failure(message)


class Renderer:
    def __init__(self, binary, tmp):
        self.binary, self.tmp, self.count = binary, tmp, 0

    def render(self, scene, name, options=(), size=(W, H), mask=False, stats=False):
        """Renders with --check-finite; returns the image (and the mask, the --stats text)."""
        self.count += 1
        base = os.path.join(self.tmp, f'{self.count:03d}_{name}')
        with open(base + '.sff', 'w') as f:
            f.write(scene.sff(name) if isinstance(scene, Scene) else scene)
        cmd = [self.binary, '--check-finite', '--size', f'{size[0]}x{size[1]}', *options,
               base + '.sff', '-o', base + '.ppm']
        if mask:
            cmd += ['--mask', base + '.msk']
        if stats:
            cmd += ['--stats']
        else:
            cmd += ['--quiet']
        p = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
        check(p.returncode == 0, f'{name}: sfftrace exit {p.returncode}: {p.stderr.strip()[-600:]}'
                                 f'\n  scene: {base}.sff')
        out = [read_ppm(base + '.ppm')]
        if mask:
            out.append(read_mask(base + '.msk'))
        if stats:
            out.append(p.stdout)
        if stats or mask:
            return tuple(out)
        return out[0]


def diff(a, b, limit=5):
    """(pixels where a channel differs by more than limit/256, largest difference)."""
    check((a.w, a.h) == (b.w, b.h), f'pictures of {a.w}x{a.h} and {b.w}x{b.h}')
    over, worst = 0, 0
    for i in range(0, len(a.data), 3):
        d = max(abs(a.data[i + k] - b.data[i + k]) for k in range(3))
        worst = max(worst, d)
        over += d > limit
    return over, worst


def expect_same(a, b, label, max_share, limit=5):
    over, worst = diff(a, b, limit)
    share = over / (a.w * a.h)
    print(f'{label}: {over} pixels ({100 * share:.3f} %) over {limit}/256, largest difference '
          f'{worst}/256 (allowed {100 * max_share:.3f} %)')
    check(share <= max_share, f'{label}: {100 * share:.3f} % of the pixels differ by more than '
                              f'{limit}/256 (at most {100 * max_share:.3f} % allowed)')


def stat(text, name):
    m = re.search(rf'^{name}\s+(\d+)', text, re.M)
    check(m is not None, f'no "{name}" in --stats')
    return int(m.group(1))


# ---- the cases --------------------------------------------------------------------------------

CASES = {}


def case(name):
    def register(fn):
        CASES[name] = fn
        return fn
    return register


def far_case(offset):
    def run(r):
        near = r.render(all_primitives(), 'near', ['--samples', '1'])
        # The picture is worth comparing: shadows and reflections show in it.
        flat = all_primitives()
        flat.surfaces[1] = FLOOR.replace('0.8 0.8 0.8 0.7', '0.8 -0.8 0.8 0.7', 1)  # noshadow
        flat.surfaces[1] = flat.surfaces[1].replace('0.25 0.25 0.25 30', '0 0 0 30')  # no mirror
        unshadowed = r.render(flat, 'near_noshadow_nomirror', ['--samples', '1'])
        over, _ = diff(near, unshadowed)
        print(f'the floor\'s shadows and reflections change {over} pixels')
        check(over > 0.05 * W * H, 'the test scene shows too little shadow and reflection')
        far = r.render(all_primitives(Xf(1, (offset,) * 3)), f'far_{offset:+g}', ['--samples', '1'])
        expect_same(far, near, f'moved by {offset:+g} in x, y and z', 0.0005)
    return run


for _offset in (9000, -9000, 90000, -90000):
    case(f'far_{_offset:+d}')(far_case(_offset))


def exact_far_case(offset):
    def run(r):
        near = r.render(checker_far_edge(), 'near', ['--samples', '1'])
        # The picture is worth comparing: its centre row lies on a cell boundary.
        sides = [r.render(checker_far_edge(boundary=b), f'boundary_{b:+g}', ['--samples', '1'])
                 for b in (-2.0 ** -20, 2.0 ** -20)]
        over, _ = diff(*sides, limit=0)
        print(f'the cell boundary moved 2^-20 off the centre row either way changes {over} pixels')
        check(over >= W, 'the centre row of corners does not lie on a cell boundary')
        far = r.render(checker_far_edge(Xf(1, (offset,) * 3)), f'far_{offset:+g}', ['--samples', '1'])
        expect_same(far, near, f'moved by {offset:+g} in x, y and z', 0.0, limit=0)
    return run


for _offset in (9000, -9000, 90000, -90000):
    case(f'exact_far_{_offset:+d}')(exact_far_case(_offset))


def exact_far_cells_case(offset):
    """exact_far's scene with checker cells of 0.7 and of 0.9, not dyadic numbers, placed so
    that a cell boundary runs along the far edge (z = -12) and another along the centre column
    (x = 0): exact arithmetic puts those corners on the boundaries, and a texture matrix applied
    with the rounding of each offset's numbers puts them on either side (0.7 at -9000, 0.9 at
    +9000)."""
    def scene(cell, xf=None, boundary=-12.0):
        return checker_far_edge(xf, boundary=boundary, cell=cell)

    def run(r):
        for cell in (0.7, 0.9):
            near = r.render(scene(cell), f'near_{cell:g}', ['--samples', '1'])
            sides = [r.render(scene(cell, boundary=-12.0 + b), f'boundary_{cell:g}_{b:+g}',
                              ['--samples', '1']) for b in (-2.0 ** -20, 2.0 ** -20)]
            over, _ = diff(*sides, limit=0)
            print(f'cells of {cell:g} moved 2^-20 off the far edge either way change {over} pixels')
            check(over >= W, f'the centre row of corners does not lie on a cell boundary of {cell:g}')
            far = r.render(scene(cell, Xf(1, (offset,) * 3)), f'far_{cell:g}_{offset:+g}',
                           ['--samples', '1'])
            expect_same(far, near, f'cells of {cell:g} moved by {offset:+g} in x, y and z', 0.0,
                        limit=0)
    return run


for _offset in (9000, -9000):
    case(f'exact_far_cells_{_offset:+d}')(exact_far_cells_case(_offset))


def scale_case(s, distance):
    def run(r):
        unit = r.render(all_primitives(), 'unit', ['--samples', '1'])
        # Scaled about the origin, then moved so the scene's centre is `distance` away.
        small = r.render(all_primitives(Xf(s, (distance / math.sqrt(3),) * 3)),
                         f'scaled_{s:g}_at_{distance:g}', ['--samples', '1'])
        expect_same(small, unit, f'scaled by {s:g} (sphere radius {s:g}) at {distance:g} from the '
                                 'origin', 0.0005)
    return run


case('tiny_1e-3_at_10')(scale_case(1e-3, 10))
case('tiny_1e-2_at_1e4')(scale_case(1e-2, 1e4))
case('tiny_1e-6_at_1')(scale_case(1e-6, 1))
case('huge_x50_at_5e4')(scale_case(50, 5e4))


@case('tiny_sphere_coverage')
def tiny_sphere_coverage(r):
    """Spheres of radius 1e-3 seen from 10 away, under half a pixel to a few pixels wide: the
    share of samples that hit them (from the background mask, 8x8 fixed supersampling) matches
    their projected area within 5 %."""
    s = Scene(eye=(0, 0, 10), look=(0, 0, 0), up=(0, 1, 0), angles=(0.5, 0.5),
              background=(0, 0, 0), ambient=(1, 1, 1))
    s.light((0, 0, 10), (1, 1, 1))
    white = s.surface('1 1 1 1 1 1 1 0 0 0 10 0 0 0 0')
    centres = [(x * 0.02, y * 0.02, 0) for x in (-2, -1, 0, 1, 2) for y in (-1, 0, 1)]
    for c in centres:
        s.sphere(white, c, 1e-3)
    size = 2 * 10 * math.tan(math.radians(0.5))  # the view's width at the spheres
    img, mask = r.render(s, 'tiny_spheres', ['--samples', '3', '--antialias', 'fixed'], size=(160, 160),
                         mask=True)
    pixel_area = (size / 160) ** 2
    hit = sum(1.0 - m for m in mask) * pixel_area
    # The projected radius at distance d is slightly more than r (perspective); d/sqrt(d^2-r^2).
    expected = len(centres) * math.pi * 1e-3 ** 2
    print(f'{len(centres)} spheres of radius 1e-3: hit area {hit:.4g}, projected area {expected:.4g}')
    check(abs(hit / expected - 1) < 0.05, f'hit area {hit:.4g} is not within 5 % of {expected:.4g}')


def huge_floor_case(kind):
    def scene(floor_kind):
        s = Scene(eye=(0, 8, 8), look=(0, 0, 0))
        s.light((5, 10, 6), (1, 1, 1))
        red, floor = s.surface(RED), s.surface(FLOOR)
        huge_floor(s, floor, floor_kind)
        s.sphere(red, (-1.5, 1, 0), 1)
        s.box(red, (1.8, 0.6, -0.5), (0.6, 0.6, 0.6))
        return s

    def run(r):
        plane = r.render(scene('polygon'), 'floor_polygon')
        huge = r.render(scene(kind), f'floor_{kind}')
        expect_same(huge, plane, f'a {kind} of radius 5e4 as the floor, against a polygon', 0.001)
    return run


for _kind in ('sphere', 'box', 'cylinder'):
    case(f'huge_{_kind}')(huge_floor_case(_kind))


def grazing_floor(kind, height):
    """The eye `height` above a huge floor, looking level along it."""
    s = Scene(eye=(0, height, 0), look=(0, height, -10), angles=(20, 20), background=(0, 0, 0))
    s.light((0, 1000, 0), (1, 1, 1))
    floor = s.surface(FLOOR)
    R = 50000.0
    if huge_floor(s, floor, kind, R):
        return s
    if kind == 'triangle':
        n = (0, 1, 0)
        s.triangles(floor, [(((-R, 0, -R), n), ((-R, 0, R), n), ((R, 0, R), n)),
                            (((-R, 0, -R), n), ((R, 0, R), n), ((R, 0, -R), n))])
    elif kind == 'patch':
        # A flat patch of 12 points (its tangent points continue the plane), corners at +-R/3.
        verts = [(gx * R / 1.5, 0, gz * R / 1.5) for gx, gz in
                 [(-0.5, -1.5), (0.5, -1.5), (-1.5, -0.5), (-0.5, -0.5), (0.5, -0.5), (1.5, -0.5),
                  (-1.5, 0.5), (-0.5, 0.5), (0.5, 0.5), (1.5, 0.5), (-0.5, 1.5), (0.5, 1.5)]]
        s.patches(floor, [tuple(range(1, 13))], verts)
    elif kind == 'csg':
        s.csg(2, lambda: s.box(floor, (0, -R / 2, 0), (R, R / 2, R)),
              lambda: s.sphere(floor, (0, -R, 0), R))
    return s


@case('grazing_eye')
def grazing_eye(r):
    """The eye 1e-3 above each kind of floor (radius or half-size 5e4), looking level: every
    pixel row below the horizon sees the floor, every row above it sees none; within a row of
    the horizon anything goes. A curved floor's horizon dips by sqrt(2h/R) = 2e-4 rad, less than
    a pixel."""
    for kind in ('polygon', 'triangle', 'sphere', 'box', 'cylinder', 'patch', 'csg'):
        img, mask = r.render(grazing_floor(kind, 1e-3), f'grazing_{kind}', mask=True, size=(64, 64))
        bad = []
        for y in range(64):
            row = mask[y * 64:(y + 1) * 64]
            missed = sum(row) / 64
            if y < 31 and missed < 1.0:
                bad.append(f'row {y} above the horizon hits ({100 * (1 - missed):.1f} %)')
            if y > 32 and missed > 0.0:
                bad.append(f'row {y} below the horizon misses ({100 * missed:.1f} %)')
        print(f'{kind}: eye 1e-3 above, {len(bad)} wrong rows')
        check(not bad, f'{kind}: ' + '; '.join(bad[:4]))


@case('grazing_light')
def grazing_light(r):
    """Lights exactly in the plane of a surface (N.L = 0, shadow rays running along it): seen from
    straight above, a floor lit only by lights in its plane, and the top face of a box lit only
    by lights in the plane of that face, look exactly as with the lights off (no speckle of
    light or shadow), near the origin and 9000 away."""
    def scene(what, lights, offset):
        s = Scene(Xf(1, (offset,) * 3), eye=(0.3, 10, 0.2), look=(0.3, 0, 0.2), up=(0, 0, -1),
                  angles=(30, 30), background=(0, 0, 0))
        y = 0.0 if what == 'floor' else 1.2
        if lights:
            for x, z in ((-30, 0), (25, 7), (3, -40)):
                s.light((x, y, z), (1, 1, 1))
        else:
            s.light((0, -1000, 0), (0, 0, 0))
        floor, blue = s.surface(FLOOR), s.surface(STRAUSS)
        if what == 'floor':
            floor_quad(s, floor)
        else:
            s.box(blue, (0, 0.6, 0), (3, 0.6, 3))  # fills the view: only its top is seen
        return s
    for what in ('floor', 'box'):
        for offset in (0, 9000):
            lit = r.render(scene(what, True, offset), f'{what}_lights_in_plane')
            dark = r.render(scene(what, False, offset), f'{what}_lights_off')
            expect_same(lit, dark, f'{what} under lights in its plane (offset {offset})', 0.0, limit=0)


@case('surface_acne')
def surface_acne(r):
    """Rays leaving surfaces: the floor as 2 x 40 x 40 triangles and the sphere and box as usual,
    lit from low angles so that any self-shadowing shows as acne: the same picture as the floor
    as one polygon, near the origin and 9000 away."""
    def scene(tessellated, offset):
        s = Scene(Xf(1, (offset,) * 3), eye=(0, 5, 10), look=(0, 0, 0))
        s.light((-12, 1.5, -4), (1, 1, 1))
        s.light((12, 2.5, 4), (0.8, 0.8, 0.8))
        floor, red = s.surface(FLOOR), s.surface(RED)
        if tessellated:
            n, half, tris = 40, 8.0, []
            step = 2 * half / n
            up = (0, 1, 0)
            for i in range(n):
                for j in range(n):
                    x0, z0 = -half + i * step, -half + j * step
                    a, b, c, d = (x0, 0, z0), (x0, 0, z0 + step), (x0 + step, 0, z0 + step), (x0 + step, 0, z0)
                    tris += [((a, up), (b, up), (c, up)), ((a, up), (c, up), (d, up))]
            s.triangles(floor, tris)
        else:
            floor_quad(s, floor)
        s.sphere(red, (-1.5, 1, 0), 1)
        s.box(red, (1.8, 0.6, -0.5), (0.6, 0.6, 0.6))
        return s
    plain = r.render(scene(False, 0), 'floor_polygon')
    for offset in (0, 9000):
        tess = r.render(scene(True, offset), f'floor_triangles_{offset}')
        expect_same(tess, plain, f'floor of 3200 triangles (offset {offset})', 0.0005)


@case('csg_coincident')
def csg_coincident(r):
    """Coincident faces in CSG: A | A, A & A are A; A - A is nothing; two glass half boxes
    united along a shared face are one glass box (an inner face would refract); near the origin
    and 90000 away."""
    def scene(build, offset=0):
        s = Scene(Xf(1, (offset,) * 3), eye=(3, 4, 6), look=(0, 0.8, 0))
        s.light((5, 10, 6), (1, 1, 1))
        floor, red, glass = s.surface(FLOOR), s.surface(RED), s.surface(GLASS)
        floor_quad(s, floor)
        build(s, red, glass)
        return s
    A = lambda s, surf: s.box(surf, (0, 1, 0), (1, 1, 1))
    B = lambda s, surf: s.sphere(surf, (0, 1, 0), 1)
    for offset in (0, 90000):
        plain_box = r.render(scene(lambda s, red, glass: A(s, red), offset), 'box')
        plain_sphere = r.render(scene(lambda s, red, glass: B(s, red), offset), 'sphere')
        nothing = r.render(scene(lambda s, red, glass: None, offset), 'nothing')
        for op, name, expected in ((0, 'A | A', 'same'), (2, 'A & A', 'same'), (1, 'A - A', 'none')):
            for shape, plain in ((A, plain_box), (B, plain_sphere)):
                img = r.render(scene(lambda s, red, glass: s.csg(op, lambda: shape(s, red),
                                                                 lambda: shape(s, red)), offset),
                               'csg')
                expect_same(img, plain if expected == 'same' else nothing,
                            f'{name} of a {"box" if shape is A else "sphere"} at {offset}', 0.0005)
        glass_box = r.render(scene(lambda s, red, glass: s.box(glass, (0, 1, 0), (1, 1, 1), refr=1.5),
                                   offset), 'glass_box')
        halves = r.render(scene(lambda s, red, glass: s.csg(
            0, lambda: s.box(glass, (0, 1, -0.5), (1, 1, 0.5), refr=1.5),
            lambda: s.box(glass, (0, 1, 0.5), (1, 1, 0.5), refr=1.5), surf=3, refr=1.5), offset),
            'glass_halves')
        expect_same(halves, glass_box, f'two glass half boxes united, at {offset}', 0.0005)


@case('degenerate_polygons')
def degenerate_polygons(r):
    """Polygons and triangles with no area (collinear, repeated, coincident vertices) are skipped
    with a warning each and change nothing; a quad with repeated and collinear extra vertices
    renders as the quad."""
    def scene(junk, messy_quad):
        s = Scene(eye=(0, 5, 8), look=(0, 0, 0))
        s.light((5, 10, 6), (1, 1, 1))
        floor, red = s.surface(FLOOR), s.surface(RED)
        if messy_quad:
            # The floor quad with a repeated corner and a vertex in the middle of an edge.
            s.polygons(floor, [(1, 2, 2, 3, 4, 5, 5)],
                       [(-8, 0, -8), (-8, 0, 8), (8, 0, 8), (8, 0, 0), (8, 0, -8)])
        else:
            floor_quad(s, floor)
        s.sphere(red, (0, 1, 0), 1)
        if junk:
            s.polygons(red, [(1, 2, 3), (1, 1, 1), (4, 5, 4, 5), (1, 2, 3, 2, 1)],
                       [(-3, 1, 0), (-2, 2, 0), (-1, 3, 0), (2, 1, 1), (3, 2, 2)])
            s.triangles(red, [(((-3, 1, 1), (0, 1, 0)), ((-2, 1, 1), (0, 1, 0)), ((-1, 1, 1), (0, 1, 0))),
                              (((2, 1, 1), (0, 0, 1)), ((2, 1, 1), (0, 0, 1)), ((3, 2, 1), (0, 0, 1))),
                              (((1, 2, 1), (1, 0, 0)), ((1, 2, 1), (1, 0, 0)), ((1, 2, 1), (1, 0, 0)))])
        return s
    clean = r.render(scene(False, False), 'clean')
    junk = r.render(scene(True, False), 'with_degenerates')
    expect_same(junk, clean, 'with 4 degenerate polygons and 3 degenerate triangles', 0.0, limit=0)
    messy = r.render(scene(False, True), 'messy_quad')
    expect_same(messy, clean, 'floor quad with a repeated and a collinear vertex', 0.001)
    # Each is reported with its line.
    path = os.path.join(r.tmp, 'degenerate_warnings.sff')
    open(path, 'w').write(scene(True, False).sff('warnings'))
    p = subprocess.run([r.binary, '--size', '16x16', path, '-o', path + '.ppm'], capture_output=True,
                       text=True)
    warnings = re.findall(r'degenerate_warnings\.sff:(\d+): warning: degenerate (polygon|triangle)',
                          p.stderr)
    print(f'warnings: {warnings}')
    check(p.returncode == 0 and len(warnings) == 7,
          f'expected 7 warnings of degenerate polygons and triangles, got: {p.stderr.strip()}')


@case('near_singular_transform')
def near_singular_transform(r):
    """Every primitive flattened by a transformation of determinant 1e-9 (y scaled by 1e-9 about
    y = 1) looks from above like the same primitives flattened by 1e-3: flat footprints, lit
    alike, with their shadows. Two limits of representation shape the scene: the triangles are
    the upper half of an octahedron, since a closed mesh flattened below the ray origin offset
    (256 float ulps, about 3e-5 of the distance from the eye) lets rays leaving its top leak
    through its bottom; and the CSG tree is flattened by 1e-6 only, since CSG fuses crossings
    within a relative 1e-9 of the distance (coincident faces), leaving a thinner tree no inside."""
    def flatten(k):
        return [[1, 0, 0, 0], [0, k, 0, 1 - k], [0, 0, 1, 0], [0, 0, 0, 1]]

    def scene(k, k_csg):
        s = Scene(eye=(0, 12, 0.5), look=(0, 0, 0), up=(0, 0, -1), angles=(25, 25))
        s.light((3, 10, 2), (1, 1, 1))
        floor, red, blue, gold = s.surface(FLOOR), s.surface(RED), s.surface(STRAUSS), s.surface(GOLD)
        floor_quad(s, floor)
        s.sphere(red, (-2.5, 1, -2), 1)
        s.transform(flatten(k))
        s.box(blue, (0, 1, -2), (0.8, 0.8, 0.8))
        s.transform(flatten(k))
        s.cone(gold, (2.5, 0, -2), 1, (2.5, 2, -2), 0.3)
        s.transform(flatten(k))
        s.triangles(gold, octahedron((-2.5, 1, 1), 1, halves=(1,)))
        s.transform(flatten(k))
        s.patches(gold, *dome_patch((0, 0.5, 1), 0.6, 2))
        s.transform(flatten(k))
        tree = s.csg(1, lambda: s.box(blue, (2.5, 1, 1), (0.9, 0.9, 0.9)),
                     lambda: s.sphere(red, (2.5, 1.9, 1), 1))
        s.transform(flatten(k_csg), tree)
        s.text(gold, (-1.5, 0.5, 3.2), 'AB', (0.9, 0.9, 0.5))
        s.transform(flatten(k))
        return s
    mild = r.render(scene(1e-3, 1e-3), 'flattened_1e-3', ['--samples', '1'])
    extreme = r.render(scene(1e-9, 1e-6), 'flattened_1e-9', ['--samples', '1'])
    expect_same(extreme, mild, 'flattened by 1e-9 (CSG 1e-6) against 1e-3', 0.001)


@case('total_internal_reflection')
def total_internal_reflection(r):
    """Glass of index 2.4 in every closed shape, the eye inside one of them, traced 8 deep with
    the least weight 0.001: every pixel is finite (--check-finite), the chains go deep (more
    than 3 refracted and 2 reflected rays per eye ray) and 1 and 2 threads give the same
    bytes."""
    def scene():
        s = Scene(eye=(0, 2.5, 7), look=(0, 1, 0))
        s.light((5, 10, 6), (1, 1, 1))
        s.light((-5, 3, -6), (0.7, 0.7, 0.7))
        floor = s.surface('1 0.8 0.8 0.8 0.7 0.7 0.7 0 0 0 30 0 0 0 0')
        glass = s.surface('1 1 1 1 0 0 0 0.05 0.05 0.05 100 0 0.95 0.95 0.95')
        s.polygons(floor, [(1, 2, 3, 4)], [(-8, 0, -8), (-8, 0, 8), (8, 0, 8), (8, 0, -8)])
        s.sphere(glass, (-2, 1, 0), 1, refr=2.4)
        s.box(glass, (0.3, 1, -0.5), (0.7, 1, 0.7), refr=2.4)
        s.csg(2, lambda: s.sphere(glass, (2.3, 1, 0.5), 1, refr=2.4),
              lambda: s.box(glass, (2.3, 1, 0.5), (0.8, 0.8, 0.8), refr=2.4), surf=2, refr=2.4)
        s.sphere(glass, (0, 2.5, 7), 0.5, refr=2.4)  # around the eye
        return s
    opts = ['--depth', '8', '--threshold', '0.001', '--samples', '1']
    one, st = r.render(scene(), 'tir_1_thread', opts + ['--threads', '1'], stats=True)
    two = r.render(scene(), 'tir_2_threads', opts + ['--threads', '2'])
    eye, refracted, reflected = stat(st, 'eye rays'), stat(st, 'refracted rays'), stat(st, 'reflected rays')
    print(f'eye rays {eye}, refracted {refracted}, reflected {reflected}')
    check(refracted > 3 * eye and reflected > 2 * eye,
          f'only {refracted} refracted and {reflected} reflected rays for {eye} eye rays')
    check(one.data == two.data, '1 and 2 threads give different pictures')


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('--bin')
    ap.add_argument('--case', action='append', help='run this case (default: all)')
    ap.add_argument('--list', action='store_true')
    ap.add_argument('--keep', help='write the scenes and pictures to this folder (default: a new '
                    'temporary folder per case, shown when the case fails)')
    a = ap.parse_args()
    if a.list:
        print('\n'.join(CASES))
        return 0
    if not a.bin:
        ap.error('--bin is required')
    names = a.case or list(CASES)
    failed = 0
    for name in names:
        if name not in CASES:
            print(f'unknown case {name}; --list lists them')
            return 2
        tmp = a.keep or tempfile.mkdtemp(prefix=f'stress-{name}-')
        os.makedirs(tmp, exist_ok=True)
        try:
            CASES[name](Renderer(os.path.abspath(a.bin), tmp))
            print(f'{name}: passed')
        except (Failure, subprocess.TimeoutExpired) as e:
            failed += 1
            print(f'{name}: FAILED: {e}\n  scenes and pictures in {tmp}')
    return 1 if failed else 0


if __name__ == '__main__':
    sys.exit(main())
