#!/usr/bin/env python3
"""The extremes suite: inputs at the edges of what sfftrace accepts, each generated here in a
temporary folder, rendered (or refused) by sfftrace and checked for concrete properties: exit
codes, the stable part of the messages, which files exist afterwards (all outputs or none, no
hidden .sfftrace-tmp-* file), and generous wall-time bounds where the point is speed (they catch
quadratic or endless behaviour, not slowness).

  extremes.py --bin build/sfftrace --case csg_left_nesting run one case (CTest runs each alone)
  extremes.py --bin build/sfftrace                         run every case
  extremes.py --list                                       the case names
  extremes.py --bin build/sfftrace --keep DIR              keep each case's files in DIR/CASE

The groups: CSG nesting (256 levels render, deeper is refused), the ray tree (256 deep renders,
deeper is refused), big blocks (10^5 elements in one block), long tokens, hostile frame names in
movie mode, all outputs or none, endless and binary input, and Ctrl-C during a render.

Every run of sfftrace happens in the case's folder (so messages name `scene.sff`, `o%s.ppm`),
with SIGINT at its default disposition; a run that ends by a signal fails the case, naming it,
unless the case sent that signal itself."""
import argparse, math, os, re, shutil, signal, subprocess, sys, tempfile, time
from stat import S_ISFIFO

# The minimal SFF header: the eye 10 in front of the origin, half-angles 30 degrees, two
# surfaces (red, blue); the objects follow, and an empty line ends them.
HEADER = '''View
0 0 10
0 0 0
0 1 0
30 30
Colors
0.2 0.3 0.4
0.1 0.1 0.1
Lights
1 5 5 10 1 1 1

Surfaces
1 0.8 0.2 0.2 0.8 0.7 0.7 0.2 0.3 0.3 30 0.8 0 0 0
1 0.2 0.2 0.8 0.8 0.7 0.7 0.2 0.3 0.3 30 0.8 0 0 0

Objects
'''
HEADER_LINES = HEADER.count('\n')  # the first object is on line HEADER_LINES + 1
MIRROR = '1 0.8 0.8 0.8 0.1 0.1 0.1 0.9 0.9 0.9 30 0 0 0 0'
SPHERE = '1 1 1.0 0 0 0 1\n'
TAN30 = math.tan(math.radians(30))
# Wall-time bounds, in seconds of a Release build: generous, they catch quadratic or endless
# behaviour, not slowness. Under the sanitizers (3-10x slower) they are SLOW times longer, except
# the bounds of events of milliseconds: 1 s for an output folder that does not exist, and
# SIGNAL_BOUND for Ctrl-C.
BIG_BOUND = 20.0  # 10^5 elements in one block
SLOW = 1.0  # set by main(): 3 when the binary is built with ASan or UBSan


def sanitized(binary):
    """Whether the launcher or the renderer beside it carries ASan's or UBSan's runtime."""
    for path in (binary, os.path.join(os.path.dirname(binary), 'sfftrace-render')):
        try:
            with open(path, 'rb') as f:
                tail = b''
                for chunk in iter(lambda: f.read(1 << 20), b''):
                    if re.search(rb'__asan_init|__ubsan_handle_', tail + chunk):
                        return True
                    tail = chunk[-32:]
        except OSError:
            pass
    return False


def sff(objects):
    return HEADER + objects + '\n'


def world_share(area, distance=10.0):
    """The share of the picture that a flat figure of `area` facing the eye at `distance` covers
    (the picture spans 2 tan 30 each way at distance 1)."""
    return area / distance ** 2 / (2 * TAN30) ** 2


def sphere_share(r, distance=10.0):
    """The share that a sphere of radius r centred on the line of sight covers."""
    t = r / math.sqrt(distance ** 2 - r ** 2)  # its silhouette's radius at distance 1
    return math.pi * t * t / (2 * TAN30) ** 2


# ---- running sfftrace -------------------------------------------------------------------------

class Failure(Exception):
    pass


def check(condition, message):
    if not condition:
        raise Failure(message)


def default_sigint():
    # A child inherits an ignored SIGINT (a background job of a non-interactive shell, say);
    # the renderer rightly keeps it ignored, so give it the default that Ctrl-C meets.
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def signal_name(rc):
    try:
        return signal.Signals(-rc).name
    except ValueError:
        return f'signal {-rc}'


def exit_status(rc):
    return f'ended by {signal_name(rc)}' if rc < 0 else f'exit {rc}'


class Result:
    def __init__(self, args, rc, out, err, wall, created):
        self.args, self.rc, self.out, self.err, self.wall, self.created = \
            args, rc, out, err, wall, created

    def describe(self):
        err = self.err if len(self.err) < 800 else self.err[:400] + ' [...] ' + self.err[-400:]
        return f'sfftrace {" ".join(self.args)[:300]}: exit {self.rc}, stderr: {err.strip()!r}'


class Case:
    """A case's folder (where the inputs are written and sfftrace runs) and its binary."""

    def __init__(self, binary, folder):
        self.binary, self.dir = binary, folder

    def path(self, name):
        return os.path.join(self.dir, name)

    def write(self, name, text):
        with open(self.path(name), 'w') as f:
            f.write(text)
        return name

    def files(self):
        return set(os.listdir(self.dir))

    def run(self, args, stdin=subprocess.DEVNULL, timeout=120):
        """Runs sfftrace in the case's folder; a run that ends by a signal fails the case."""
        before = self.files()
        t = time.monotonic()
        try:
            p = subprocess.run([self.binary, *args], cwd=self.dir, stdin=stdin,
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, timeout=timeout,
                               preexec_fn=default_sigint)
        except subprocess.TimeoutExpired:
            raise Failure(f'sfftrace {" ".join(args)[:300]}: still running after {timeout} s '
                          '(killed)')
        wall = time.monotonic() - t
        r = Result(args, p.returncode, p.stdout.decode('utf-8', 'replace'),
                   p.stderr.decode('utf-8', 'replace'), wall, self.files() - before)
        check(r.rc >= 0, f'ended by {signal_name(r.rc)}: {r.describe()}')
        return r

    def start(self, args):
        before = self.files()
        p = subprocess.Popen([self.binary, *args], cwd=self.dir, stdin=subprocess.DEVNULL,
                             stdout=subprocess.DEVNULL,
                             stderr=subprocess.PIPE, preexec_fn=default_sigint)
        return p, before


def expect_ok(r, created):
    check(r.rc == 0, f'expected exit 0: {r.describe()}')
    check(r.created == set(created), f'expected the new files {sorted(created)}, found '
                                     f'{sorted(r.created)}: {r.describe()}')


def expect_refused(r, *needles):
    """Exit 1, each needle in stderr, and no file at all left behind."""
    check(r.rc == 1, f'expected exit 1: {r.describe()}')
    for needle in needles:
        check(needle in r.err, f'expected {needle!r} in stderr: {r.describe()}')
    check(not r.created, f'a refused run left {sorted(r.created)}: {r.describe()}')


def expect_within(r, seconds, what, scaled=True):
    if scaled:
        seconds *= SLOW
    print(f'{what}: {r.wall:.3f} s (bound {seconds:g} s)')
    check(r.wall < seconds, f'{what} took {r.wall:.2f} s, more than {seconds:g} s')


def no_tmp_files(case):
    left = [n for n in case.files() if n.startswith('.sfftrace-tmp-')]
    check(not left, f'temporary files left: {left}')


def read_ppm(path):
    data = open(path, 'rb').read()
    m = re.match(rb'P6\s+(\d+)\s+(\d+)\s+255\s', data)
    check(m is not None, f'{path}: not a P6 PPM')
    w, h = int(m.group(1)), int(m.group(2))
    pixels = data[m.end():]
    check(len(pixels) == 3 * w * h, f'{path}: {len(pixels)} bytes of pixels for {w}x{h}')
    return w, h, pixels


def hit_share(path, size):
    """The share of samples that hit something, from a background mask (sff.md §4)."""
    data = open(path, 'rb').read()
    w, h = data[0] | data[1] << 8, data[2] | data[3] << 8
    check((w, h) == size and len(data) == 4 + w * h, f'{path}: not a {size[0]}x{size[1]} mask')
    missed = [1.0 if b == 255 else b / 256.0 for b in data[4:]]
    return 1.0 - sum(missed) / len(missed)


def expect_share(case, mask, size, expected, what, tolerance=0.15):
    share = hit_share(case.path(mask), size)
    print(f'{what}: {100 * share:.2f} % of the samples hit (expected {100 * expected:.2f} % '
          f'+- {100 * tolerance:.0f} %)')
    check(abs(share - expected) <= tolerance * expected,
          f'{what}: {100 * share:.2f} % of the samples hit, expected {100 * expected:.2f} %')


# ---- the cases --------------------------------------------------------------------------------

CASES = {}


def case(name):
    def register(fn):
        CASES[name] = fn
        return fn
    return register


# -- CSG nesting: CSG_LIMIT levels, and no more --

# The deepest CSG nesting: rtrace's default +C (sff.md §2). It was 1000 until commit 2e9d32a
# ("the nesting limit at the reference's +C 256"): at 1000 the builder's recursion overflowed
# the 8 MB stack under ASan.
CSG_LIMIT = 256


def left_nested(n):
    """n unions, each with the nesting in its left subtree: `66 0 0 0 0` n times, a sphere, then
    `66 1`, a sphere, `66 2` n times."""
    return sff('66 0 0 0 0\n' * n + SPHERE + '66 1\n1 2 1.0 0.5 0 0 1\n66 2\n' * n)


def right_nested(n):
    """n unions, each with the nesting in its right subtree."""
    return sff(('66 0 0 0 0\n' + SPHERE + '66 1\n') * n + '1 2 1.0 0.5 0 0 1\n' + '66 2\n' * n)


def union_share():
    """Two unit spheres 0.5 apart: their discs' union, seen from 10 away (roughly)."""
    d = 0.5
    lens = 2 * math.acos(d / 2) - d / 2 * math.sqrt(4 - d * d)
    return world_share(2 * math.pi - lens, 9.95)


def csg_deep_case(nest, opening_line):
    def run(c):
        c.write('scene.sff', nest(CSG_LIMIT))
        r = c.run(['--size', '32x32', 'scene.sff', '-o', 'out.ppm', '--mask', 'out.msk'])
        expect_ok(r, {'out.ppm', 'out.msk'})
        read_ppm(c.path('out.ppm'))
        expect_share(c, 'out.msk', (32, 32), union_share(), f'a union nested {CSG_LIMIT} deep',
                     0.2)
        # The same union, one level deep: the same picture within a few pixels.
        c.write('flat.sff', nest(1))
        flat = c.run(['--size', '32x32', 'flat.sff', '-o', 'flat.ppm'])
        expect_ok(flat, {'flat.ppm'})
        a, b = read_ppm(c.path('out.ppm'))[2], read_ppm(c.path('flat.ppm'))[2]
        over = sum(max(abs(a[i + k] - b[i + k]) for k in range(3)) > 5 for i in range(0, len(a), 3))
        print(f'{CSG_LIMIT} deep against 1 deep: {over} of {32 * 32} pixels differ by more '
              'than 5/256')
        check(over <= 10, f'the union nested {CSG_LIMIT} deep differs from one level in {over} '
                          'pixels')

        for n in (CSG_LIMIT + 1, 1000, 10 ** 4, 10 ** 5):
            os.remove(c.path('scene.sff'))
            c.write('scene.sff', nest(n))
            r = c.run(['--size', '32x32', 'scene.sff', '-o', 'deep.ppm'])
            expect_refused(r, f'scene.sff:{opening_line}: too many CSG LEVELS: CSG trees and '
                              f'lists nest at most {CSG_LIMIT} levels deep')
            expect_within(r, BIG_BOUND, f'refusing {n} levels')
            no_tmp_files(c)
    return run


# The line of the (CSG_LIMIT + 1)th opening `66 0`: left-nested, one a line from the first
# object's line on; right-nested, one every 3 lines.
case('csg_left_nesting')(csg_deep_case(left_nested, HEADER_LINES + 1 + CSG_LIMIT))
case('csg_right_nesting')(csg_deep_case(right_nested, HEADER_LINES + 1 + 3 * CSG_LIMIT))


# -- the ray tree: 256 deep, and no more --

def mirrors():
    """Two facing mirror slabs (half-size 50000) with the eye and the light between them: every
    ray bounces until the depth limit."""
    head = HEADER.split('Surfaces\n')[0]
    return (head + 'Surfaces\n' + MIRROR + '\n\nObjects\n'
            '2 1 1.0 0 0 -3 50000 50000 0.5\n2 1 1.0 0 0 13 50000 50000 0.5\n\n')


def stat(text, name):
    m = re.search(rf'^{name}\s+(\d+)', text, re.M)
    check(m is not None, f'no "{name}" in --stats: {text!r}')
    return int(m.group(1))


@case('ray_tree_256')
def ray_tree_256(c):
    """--depth 256 --threshold 1e-300 between two mirrors: exit 0 with 1 and 2 threads, every eye
    ray reflected 255 times, the same bytes."""
    c.write('mirrors.sff', mirrors())
    pictures = []
    for threads in ('1', '2'):
        out = f't{threads}.ppm'
        r = c.run(['--depth', '256', '--threshold', '1e-300', '--size', '32x32', '--threads',
                   threads, '--stats', 'mirrors.sff', '-o', out])
        expect_ok(r, {out})
        eye, reflected = stat(r.out, 'eye rays'), stat(r.out, 'reflected rays')
        print(f'{threads} thread(s): {eye} eye rays, {reflected} reflected rays, {r.wall:.3f} s')
        check(reflected == 255 * eye, f'{reflected} reflected rays for {eye} eye rays, expected '
                                      f'255 each (a ray tree 256 deep)')
        pictures.append(read_ppm(c.path(out)))
    check(pictures[0] == pictures[1], '1 and 2 threads give different pictures')


@case('ray_tree_too_deep')
def ray_tree_too_deep(c):
    c.write('mirrors.sff', mirrors())
    for depth in ('257', '3000'):
        r = c.run(['--depth', depth, '--threshold', '1e-300', '--size', '32x32', 'mirrors.sff',
                   '-o', 'out.ppm'])
        expect_refused(r, f'option --depth: {depth} must be a whole number from 1 to 256')


# -- big blocks: 10^5 elements in one block --

def big_case(build, expected_share, what, tolerance=0.15, size=64):
    """build(case) writes the scene and returns its name; the render must end well within
    BIG_BOUND with exit 0, no warning, and the expected share of the picture covered."""
    def run(c):
        scene = build(c)
        r = c.run(['--size', f'{size}x{size}', scene, '-o', 'out.ppm', '--mask', 'out.msk'])
        expect_ok(r, {'out.ppm', 'out.msk'})
        expect_within(r, BIG_BOUND, what)
        problems = []
        if 'warning' in r.err:
            problems.append(f'unexpected warnings: {r.err.strip()[:600]!r}')
        try:
            expect_share(c, 'out.msk', (size, size), expected_share, what, tolerance)
        except Failure as e:
            problems.append(str(e))
        check(not problems, f'{what}: ' + '; '.join(problems))
    return run


def grid(nx, ny, half=3.0):
    """The cells of an nx x ny grid over the square [-half, half]^2: (x0, y0, dx, dy)."""
    dx, dy = 2 * half / nx, 2 * half / ny
    return [(-half + i * dx, -half + j * dy, dx, dy) for j in range(ny) for i in range(nx)]


def g(v):
    return f'{v:.17g}'


def triangles_100000(c):
    """10^5 triangles tiling [-3, 3]^2 (250 x 200 squares, 2 triangles each) in one block."""
    lines = ['6 1 1.0 0 0 0 1 1 1 -']
    for x, y, dx, dy in grid(250, 200):
        a, b, cc, d = (x, y), (x + dx, y), (x + dx, y + dy), (x, y + dy)
        for p in (a, b, cc, a, cc, d):
            lines.append(f'{g(p[0])} {g(p[1])} 0 0 0 1')
    assert len(lines) == 1 + 3 * 10 ** 5
    return c.write('scene.sff', sff('\n'.join(lines) + '\n\n'))


def star(n):
    """A star of n vertices alternating radius 3 and 2.5 (a simple polygon: the angles rise)."""
    points = []
    for i in range(n):
        a, r = 2 * math.pi * i / n, 3.0 if i % 2 == 0 else 2.5
        points.append(f'{g(r * math.cos(a))} {g(r * math.sin(a))} 0')
    return points


STAR_AREA = 0.5 * 3.0 * 2.5 * 2 * math.pi  # n triangles of sides 3 and 2.5 round the centre


def polygon_100000(c):
    n = 10 ** 5
    return c.write('scene.sff', sff('5 1 1.0 0 0 0 1 1 1 -\n' + f'{n} '
                                    + ' '.join(str(i + 1) for i in range(n)) + '\n\n'
                                    + '\n'.join(star(n)) + '\n\n'))


def quads_25000(c):
    """25000 quads tiling [-3, 3]^2 (125 x 200), each with its own 4 vertices, in one block."""
    polys, verts = [], []
    for x, y, dx, dy in grid(125, 200):
        b = len(verts)
        verts += [(x, y), (x + dx, y), (x + dx, y + dy), (x, y + dy)]
        polys.append(f'4 {b + 1} {b + 2} {b + 3} {b + 4}')
    assert len(polys) == 25000
    return c.write('scene.sff', sff('5 1 1.0 0 0 0 1 1 1 -\n' + '\n'.join(polys) + '\n\n'
                                    + '\n'.join(f'{g(x)} {g(y)} 0' for x, y in verts) + '\n\n'))


def nff_polygon_100000(c):
    n = 10 ** 5
    return c.write('scene.nff', 'v\nfrom 0 0 10\nat 0 0 0\nup 0 1 0\nangle 60\nhither 1\n'
                                'resolution 64 64\nb 0.2 0.3 0.4\nl 5 5 10\n'
                                'f 0.8 0.2 0.2 0.8 0.2 30 0 1\n'
                                f'p {n}\n' + '\n'.join(star(n)) + '\n')


def scn_spheres_100000(c):
    """10^5 sphere lines, 250 x 400 overlapping spheres of radius 0.02 filling [-3, 3]^2."""
    lines = ['eye 0 0 10', 'look 0 0 0', 'fov 30', 'light point 5 5 10', 'surface matte white']
    for x, y, dx, dy in grid(250, 400):
        lines.append(f'sphere {g(x + dx / 2)} {g(y + dy / 2)} 0 0.02')
    assert len(lines) == 5 + 10 ** 5
    return c.write('scene.scn', '\n'.join(lines) + '\n')


def csg_wide_10000(c):
    """A union whose left side holds 10^4 spheres (100 x 100, radius 0.05, overlapping) over
    [-3, 3]^2 and whose right side is one sphere in front of them."""
    spheres = [f'1 1 1.0 {g(x + dx / 2)} {g(y + dy / 2)} 0 0.05' for x, y, dx, dy in grid(100, 100)]
    return c.write('scene.sff', sff('66 0 0 0 0\n' + '\n'.join(spheres)
                                    + '\n66 1\n1 2 1.0 0 0 1 0.5\n66 2\n'))


case('big_triangles_100000')(big_case(triangles_100000, world_share(36), '10^5 triangles'))
# A star's share is within 10 %: the triangle fan of its outline fills the notches, covering the
# disc of radius 3 (20 % more).
case('big_polygon_100000')(big_case(polygon_100000, world_share(STAR_AREA),
                                    'a polygon of 10^5 vertices', 0.1))
case('big_quads_25000')(big_case(quads_25000, world_share(36), '25000 quads'))
case('big_nff_polygon_100000')(big_case(nff_polygon_100000, world_share(STAR_AREA),
                                        'an NFF polygon of 10^5 vertices', 0.1))
case('big_scn_spheres_100000')(big_case(scn_spheres_100000, world_share(6.02 * 6.02),
                                        '10^5 SCN spheres'))
# Every ray that meets the union's box tests the 10^4 spheres one after another (about 0.1 ms a
# ray in Release): 32x32 keeps it within seconds under the sanitizers.
case('big_csg_wide_10000')(big_case(csg_wide_10000, world_share(6.02 * 6.02),
                                    'a union of 10^4 spheres and one', size=32))


# -- long tokens --

SCN_HEAD = 'eye 0 0 10\nlook 0 0 0\nfov 30\nlight point 5 5 10\n'


@case('long_scn_color_name')
def long_scn_color_name(c):
    """A colour name of 10^6 letters: refused fast, the name cut to 40 letters."""
    c.write('scene.scn', SCN_HEAD + 'surface matte ' + 'a' * 10 ** 6 + '\nsphere 0 0 0 1\n')
    r = c.run(['--size', '32x32', 'scene.scn', '-o', 'out.ppm'])
    expect_refused(r, 'cannot find COLOR "' + 'a' * 40 + '..."')
    check(len(r.err) < 300, f'a message of {len(r.err)} characters: {r.err[:400]!r}')
    expect_within(r, 2.0, 'refusing a name of 10^6 letters')


@case('long_scn_expression')
def long_scn_expression(c):
    """A radius written (1/1/.../1) with 10^5 divisions: renders the unit sphere fast."""
    c.write('scene.scn', SCN_HEAD + 'surface matte white\nsphere 0 0 0 (1' + '/1' * 10 ** 5
            + ')\n')
    r = c.run(['--size', '64x64', 'scene.scn', '-o', 'out.ppm', '--mask', 'out.msk'])
    expect_ok(r, {'out.ppm', 'out.msk'})
    expect_within(r, 5.0, 'an expression of 10^5 divisions')
    expect_share(c, 'out.msk', (64, 64), sphere_share(1.0), 'the sphere of radius (1/1/.../1)')


@case('long_sff_number')
def long_sff_number(c):
    """A sphere radius of 10^6 digits (10^999999): not a finite number, said briefly."""
    c.write('scene.sff', sff('1 1 1.0 0 0 0 ' + '1' * 10 ** 6 + '\n'))
    r = c.run(['--size', '32x32', 'scene.sff', '-o', 'out.ppm'])
    expect_refused(r, f'scene.sff:{HEADER_LINES + 1}:', 'is not a finite number')
    check(len(r.err) < 300, f'a message of {len(r.err)} characters: {r.err[:400]!r}')
    expect_within(r, 2.0, 'refusing a number of 10^6 digits')


@case('long_file_name')
def long_file_name(c):
    """A polygon data file name of 10^5 characters."""
    c.write('scene.sff', sff('5 1 1.0 0 0 0 1 1 1 ' + 'f' * (10 ** 5 - 4) + '.dat\n'))
    r = c.run(['--size', '32x32', 'scene.sff', '-o', 'out.ppm'])
    expect_refused(r, f'scene.sff:{HEADER_LINES + 1}:', 'is longer than any name (4096 characters)')
    check(len(r.err) < 400, f'a message of {len(r.err)} characters: {r.err[:500]!r}')
    expect_within(r, 2.0, 'refusing a name of 10^5 characters')


# -- hostile names in movie mode --

def movie(c):
    c.write('scene.sff', sff(SPHERE))
    c.write('eyes.txt', '0 0 10\n0 0 12\n')
    return ['--size', '16x16', '--movie-eye', 'eyes.txt', 'scene.sff']


@case('movie_bad_names')
def movie_bad_names(c):
    """Frame names that are not one %d or %0Nd (with %% for a percent sign) are refused before
    anything is written."""
    args = movie(c)
    for name in ('o%s.ppm', 'o%n.ppm', 'o%x.ppm', 'o%99999999d.ppm', 'f%d%d.ppm', 'o%%d.ppm'):
        r = c.run(args + ['-o', name])
        expect_refused(r, f"the image name '{name}':")
        print(f'{name}: {r.err.strip()}')


@case('movie_numbered_names')
def movie_numbered_names(c):
    """o%03d.ppm writes o001.ppm and o002.ppm, p%%%d.ppm writes p%1.ppm and p%2.ppm: two
    different frames (the eye moves)."""
    args = movie(c)
    for name, frames in (('o%03d.ppm', ('o001.ppm', 'o002.ppm')),
                         ('p%%%d.ppm', ('p%1.ppm', 'p%2.ppm'))):
        r = c.run(args + ['-o', name])
        expect_ok(r, set(frames))
        first, second = (read_ppm(c.path(f)) for f in frames)
        check(first[:2] == second[:2] == (16, 16), 'frames not of 16x16')
        check(first != second, f'{frames[0]} and {frames[1]} are the same picture')


@case('movie_fewer_frames_than_asked')
def movie_fewer_frames_than_asked(c):
    """More frames asked for than the movie files hold: the frames they hold are rendered, with a
    warning that says both numbers."""
    args = movie(c)
    for frames in (['--movie-frames', '5'], ['M+5']):
        r = c.run(frames + args + ['-o', 'f%d.ppm'])
        expect_ok(r, {'f1.ppm', 'f2.ppm'})
        check('5 movie frames asked for (--movie-frames, M+), the movie files hold 2' in r.err,
              f'no warning of the missing frames: {r.describe()}')
        for name in r.created:
            os.remove(c.path(name))


@case('movie_bad_mask_name')
def movie_bad_mask_name(c):
    args = movie(c)
    r = c.run(args + ['-o', 'f%d.ppm', '--mask', 'm%s.pic'])
    expect_refused(r, "the mask name 'm%s.pic':")
    r = c.run(args + ['-o', 'f%d.ppm', '--raw', 'r%s.pic'])
    expect_refused(r, "'r%s.pic':")


@case('percent_name_single_image')
def percent_name_single_image(c):
    """Without movie mode a name is only a name: o%s.ppm is written as such."""
    c.write('scene.sff', sff(SPHERE))
    for name in ('o%s.ppm', 'o%n%d.ppm'):
        r = c.run(['--size', '16x16', 'scene.sff', '-o', name])
        expect_ok(r, {name})
        read_ppm(c.path(name))


# -- all outputs or none --

@case('outputs_missing_dir')
def outputs_missing_dir(c):
    c.write('scene.sff', sff(SPHERE))
    for option in ('--mask', '--raw'):
        name = f'nodir/{option[2]}.pic'
        r = c.run(['--size', '16x16', 'scene.sff', option, name, '-o', 'out.ppm'])
        expect_refused(r, f'{name}: cannot write: No such file or directory')


@case('outputs_is_directory')
def outputs_is_directory(c):
    c.write('scene.sff', sff(SPHERE))
    os.mkdir(c.path('adir'))
    for extra in (['--mask', 'adir', '-o', 'out.ppm'], ['--raw', 'adir', '-o', 'out.ppm'],
                  ['-o', 'adir']):
        r = c.run(['--size', '16x16', 'scene.sff'] + extra)
        expect_refused(r, 'adir: cannot write: Is a directory')
        check(not os.listdir(c.path('adir')), f'files in adir: {os.listdir(c.path("adir"))}')


def heavy(c):
    """A sphere filling most of the view before a big box: slow with --samples 3 --antialias
    fixed (minutes at 2048x2048)."""
    return c.write('heavy.sff', sff('1 1 1.0 0 0 0 5\n2 2 1.0 0 0 -6 20 20 1\n'))


@case('output_fails_fast')
def output_fails_fast(c):
    """An output in a missing folder fails before a render of seconds starts."""
    args = ['--size', '2048x2048', '--samples', '3', '--antialias', 'fixed', '--quiet', heavy(c)]
    r = c.run(args + ['-o', '/no/such/dir/out.png'])
    expect_refused(r, '/no/such/dir/out.png: cannot write: No such file or directory')
    expect_within(r, 1.0, 'failing on /no/such/dir/out.png', scaled=False)
    r = c.run(args + ['--mask', 'm.pic', '-o', '/no/such/dir/out.png'])
    expect_refused(r, '/no/such/dir/out.png: cannot write: No such file or directory')
    expect_within(r, 1.0, 'failing on /no/such/dir/out.png with a mask', scaled=False)
    # The same render into a folder that exists is still running after 1.5 s.
    p, _ = c.start(args + ['-o', 'out.png'])
    time.sleep(1.5)
    running = p.poll() is None
    p.send_signal(signal.SIGTERM)
    try:
        p.communicate(timeout=10)
    except subprocess.TimeoutExpired:
        p.kill()
        p.communicate()
        raise Failure('the render went on for 10 s after SIGTERM')
    check(running, f'the render ended within 1.5 s ({exit_status(p.returncode)}): the scene is '
                   'too light to show that the error comes first')
    print('the same render into a folder that exists was still running after 1.5 s')


@case('output_format_fails_fast')
def output_format_fails_fast(c):
    """An output name that no writer takes (the image, the mask, the raw image, movie frames,
    sfftrace convert's) is refused before the scene or image is read, naming its extension and
    the formats that are written: a 4096x4096 render of minutes never starts."""
    args = ['--size', '4096x4096', '--samples', '3', '--antialias', 'fixed', '--quiet', heavy(c)]
    c.write('eyes.txt', '0 0 10\n0 0 12\n')
    known = "(sfftrace writes .pic, .ppm, .png and OpenImageIO's .exr, .tif, .jpg, "
    for extra, name in ((['-o', 'out.xyz'], 'out.xyz'),
                        (['-o', 'out.png', '--mask', 'm.xyz'], 'm.xyz'),
                        (['-o', 'out.png', '--raw', 'r.XYZ'], 'r.XYZ'),
                        (['--movie-eye', 'eyes.txt', '-o', 'f%03d.xyz'], 'f001.xyz')):
        r = c.run(args + extra)
        ext = name[name.index('.'):]
        expect_refused(r, f"{name}: cannot write: no image format is written as '{ext}' {known}")
        # OpenImageIO's module is loaded to ask it (0.4 s on an idle machine); the render would
        # take minutes.
        expect_within(r, 2.0, f'refusing {name}')
    r = c.run(['convert', 'nosuch.pic', 'x.xyz'])
    expect_refused(r, f"x.xyz: cannot write: no image format is written as '.xyz' {known}")


@case('output_not_regular_file')
def output_not_regular_file(c):
    """An output path that names a FIFO (or a device) is refused before the scene is read: the
    finished file would be renamed over it, not written to it. The FIFO stays a FIFO."""
    c.write('scene.sff', sff(SPHERE))
    os.mkfifo(c.path('fifo.ppm'))
    for extra in (['-o', 'fifo.ppm'], ['-o', 'out.png', '--mask', 'fifo.ppm'],
                  ['-o', 'out.png', '--raw', 'fifo.ppm'], ['--to-sff', 'fifo.ppm']):
        r = c.run(['--size', '16x16', 'scene.sff'] + extra, timeout=30)
        expect_refused(r, 'fifo.ppm: cannot write: it is a FIFO, not a regular file')
        check(S_ISFIFO(os.lstat(c.path('fifo.ppm')).st_mode), 'fifo.ppm is no FIFO now')
    r = c.run(['convert', 'nosuch.pic', 'fifo.ppm'])
    expect_refused(r, 'fifo.ppm: cannot write: it is a FIFO, not a regular file')
    # Standard output is written as "-".
    r = c.run(['--size', '16x16', 'O1', 'scene.sff', '-'])
    check(r.rc == 0 and r.out.startswith('P6\n16\n16\n255\n'), f'no PPM on stdout: {r.describe()}')


@case('movie_mask_missing_dir')
def movie_mask_missing_dir(c):
    args = movie(c)
    r = c.run(args + ['-o', 'f%d.ppm', '--mask', 'nodir/m%d.pic'])
    expect_refused(r, 'nodir/m', 'cannot write: No such file or directory')


# -- endless and binary input --

def binary_case(args_of, needle, stdin_path=None):
    def run(c):
        c.write('scene.sff', sff(SPHERE))
        stdin = open(stdin_path, 'rb') if stdin_path else subprocess.DEVNULL
        try:
            r = c.run(['--size', '16x16'] + args_of, stdin=stdin, timeout=30)
        finally:
            if stdin_path:
                stdin.close()
        expect_refused(r, needle)
        print(r.err.strip())
        expect_within(r, 2.0, 'refusing binary input')
    return run


NUL = 'a NUL byte: this is binary data'
case('binary_dev_zero_scene')(binary_case(['/dev/zero', '-o', 'out.ppm'], NUL))
case('binary_dev_zero_stdin')(binary_case(['-', '-o', 'out.ppm'], NUL, '/dev/zero'))
case('binary_dev_zero_movie_eye')(binary_case(['--movie-eye', '/dev/zero', 'scene.sff', '-o',
                                               'f%d.ppm'], NUL))
case('binary_dev_urandom_scene')(binary_case(['/dev/urandom', '-o', 'out.ppm'], NUL))


@case('foreign_scene_on_stdin')
def foreign_scene_on_stdin(c):
    """A POV-Ray scene, and bytes that are mostly no text (but no NUL), are named for what they
    are, as a file and on standard input."""
    c.write('scene.pov', '#include "colors.inc"\ncamera { location <0, 1, -5> }\n')
    with open(c.path('noise.sff'), 'wb') as f:
        f.write(bytes(1 + (i * 2654435761 >> 7) % 255 for i in range(3000)))
    for name, kind in (('scene.pov', 'a POV-Ray scene'),
                       ('noise.sff', 'binary data (most of its first bytes are no text)')):
        r = c.run(['--size', '16x16', name, '-o', 'out.ppm'])
        expect_refused(r, f'{name}: this is {kind}, which sfftrace does not read')
        with open(c.path(name), 'rb') as stdin:
            r = c.run(['--size', '16x16', '-', '-o', 'out.ppm'], stdin=stdin)
        expect_refused(r, f'<stdin>: this is {kind}, which sfftrace does not read')


@case('fifo_polygon_file')
def fifo_polygon_file(c):
    """A FIFO named as polygon data is refused without opening it (nobody writes to it)."""
    os.mkfifo(c.path('FIFONAME'))
    c.write('scene.sff', sff('5 1 1.0 0 0 0 1 1 1 FIFONAME\n'))
    r = c.run(['--size', '16x16', 'scene.sff', '-o', 'out.ppm'], timeout=30)
    expect_refused(r, f'scene.sff:{HEADER_LINES + 1}:', 'it is a FIFO, not a regular file')
    expect_within(r, 2.0, 'refusing a FIFO')


@case('png_as_scene')
def png_as_scene(c):
    c.write('scene.sff', sff(SPHERE))
    expect_ok(c.run(['--size', '16x16', 'scene.sff', '-o', 'img.png']), {'img.png'})
    r = c.run(['--size', '16x16', 'img.png', '-o', 'out.ppm'])
    expect_refused(r, 'img.png: this is a PNG image')
    expect_within(r, 2.0, 'refusing a PNG file')


# -- Ctrl-C --

# The longest a run may take to end after SIGINT, SIGTERM or SIGHUP: the half a second.
# The handler removes the temporaries and ends the process at once, so sanitizers change nothing.
SIGNAL_BOUND = 0.5


def wait_for(condition, seconds, what):
    deadline = time.monotonic() + seconds * SLOW
    while not condition():
        if time.monotonic() > deadline:
            raise Failure(f'{what}: not within {seconds * SLOW:g} s')
        time.sleep(0.02)


def interrupt_case(outputs, sig=signal.SIGINT, movie=False):
    """A render of minutes (a movie of 50 frames of a few seconds each: frames written while the
    rest renders, staged), sent `sig` once it runs (a movie's first numbered frame staged): it
    ends within SIGNAL_BOUND s, by that signal (or with 128 + its number), and leaves no file:
    no image, mask, raw image or frame, no .sfftrace-tmp-*."""
    def run(c):
        scene = heavy(c)
        args = ['--samples', '3', '--antialias', 'fixed', '--quiet', scene] + outputs
        if movie:
            c.write('eyes.txt', '0 0 10\n' * 50)
            args = ['--size', '100x100', '--movie-eye', 'eyes.txt'] + args
        else:
            args = ['--size', '3000x3000'] + args
        p, before = c.start(args)
        try:
            if movie:
                staged = lambda: any(n.startswith('.sfftrace-tmp-') for n in c.files() - before)
                wait_for(staged, 30, 'a movie frame staged')
            time.sleep(0.5)
            if p.poll() is not None:
                raise Failure(f'the render ended before {sig.name} ({exit_status(p.returncode)}, '
                              f'{p.stderr.read().decode(errors="replace").strip()!r})')
        except Failure:
            p.kill()
            p.communicate()
            raise
        during = sorted(c.files() - before)
        t = time.monotonic()
        p.send_signal(sig)
        try:
            _, err = p.communicate(timeout=10)
        except subprocess.TimeoutExpired:
            p.kill()
            p.communicate()
            raise Failure(f'still running 10 s after {sig.name} (killed)')
        dt = time.monotonic() - t
        err = err.decode('utf-8', 'replace').strip()
        print(f'{sig.name} to {" ".join(outputs)}: exit {p.returncode} after {dt:.3f} s; files '
              f'while rendering: {during}; stderr: {err!r}')
        check(p.returncode in (-sig, 128 + sig),
              f'after {sig.name}: {exit_status(p.returncode)}, stderr: {err!r}')
        check(dt < SIGNAL_BOUND,
              f'{dt:.2f} s from {sig.name} to the end, more than {SIGNAL_BOUND:g} s')
        left = sorted(c.files() - before)
        check(not left, f'after {sig.name} these files are left: {left}')
    return run


# Every kind of output: the reference's formats (written row by row as the render goes), PNG
# (written here), OpenImageIO's formats, the mask and raw images beside an image, numbered movie
# frames (each staged as it is done) and a movie appended to one file.
for _ext in ('pic', 'ppm', 'png', 'exr', 'tif', 'jpg'):
    case(f'sigint_{_ext}')(interrupt_case(['-o', f'out.{_ext}']))
case('sigint_mask_raw')(interrupt_case(['-o', 'out.png', '--mask', 'mask.pic', '--raw', 'raw.exr']))
case('sigint_movie_frames')(interrupt_case(['-o', 'f%03d.png', '--mask', 'm%03d.pic'], movie=True))
case('sigint_movie_pic')(interrupt_case(['-o', 'movie.pic', '--mask', 'mask.pic'], movie=True))
case('sigterm_pic')(interrupt_case(['-o', 'out.pic'], signal.SIGTERM))
case('sighup_movie_frames')(interrupt_case(['-o', 'f%03d.exr'], signal.SIGHUP, movie=True))


def main():
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('--bin')
    ap.add_argument('--case', action='append', help='run this case (default: all)')
    ap.add_argument('--list', action='store_true')
    ap.add_argument('--keep', help='keep each case\'s inputs and outputs in DIR/CASE (emptied '
                    'first; default: a new temporary folder per case, removed when it passes)')
    a = ap.parse_args()
    if a.list:
        print('\n'.join(CASES))
        return 0
    if not a.bin:
        ap.error('--bin is required')
    names = a.case or list(CASES)
    for name in names:
        if name not in CASES:
            print(f'unknown case {name}; --list lists them')
            return 2
    binary = os.path.abspath(a.bin)
    global SLOW
    SLOW = 3.0 if sanitized(binary) else 1.0
    if SLOW != 1.0:
        print(f'{a.bin} is built with sanitizers: time bounds x{SLOW:g} (but those of events)')
    failed = 0
    for name in names:
        if a.keep:
            folder = os.path.join(os.path.abspath(a.keep), name)
            shutil.rmtree(folder, ignore_errors=True)
            os.makedirs(folder)
        else:
            folder = tempfile.mkdtemp(prefix=f'extremes-{name}-')
        t = time.monotonic()
        try:
            CASES[name](Case(binary, folder))
            print(f'{name}: passed ({time.monotonic() - t:.1f} s)')
            if not a.keep:
                shutil.rmtree(folder, ignore_errors=True)
        except Failure as e:
            failed += 1
            print(f'{name}: FAILED: {e}\n  its files are in {folder}')
        sys.stdout.flush()
    return 1 if failed else 0


if __name__ == '__main__':
    sys.exit(main())
