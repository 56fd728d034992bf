#!/usr/bin/env python3
"""Tiles and crops merge into the very picture of one whole render, for every option: for each
option set, the whole render (PNG, PIC, PPM, EXR, with mask and raw image) against 3 tiles (and
7) (--tile I/N, EXR, merged by sfftrace merge: the same bytes in PNG, PIC, PPM and the mask and
raw PIC, the same values in EXR, compared with sfftrace diff --fail 0) and against crops at odd
places (the same bytes as the whole picture's window). Then the bad cases of merge: a missing
tile, missing rows between tiles of different counts, a missing window beside a crop, an overlap
(the same tile twice), a tile of other options or of another scene, a file that is no tile:
each an error that names the tile or the missing pixels, and no image written. Without the
reference data (--shared missing) the option sets that need its scenes are skipped, and the
output says how many."""
import argparse, os, shutil, subprocess, sys, tempfile

ap = argparse.ArgumentParser()
ap.add_argument('--bin', required=True)
ap.add_argument('--shared', required=True)
ap.add_argument('--scene', required=True, help='a bundled scene (for runs without ../shared)')
a = ap.parse_args()
a.bin, a.scene = os.path.abspath(a.bin), os.path.abspath(a.scene)
tmp = tempfile.mkdtemp(prefix='tiles-check-')
failures = []


def run(*args, ok=True, cwd=None):
    p = subprocess.run([a.bin, *args], capture_output=True, text=True, timeout=300, cwd=cwd or tmp)
    if ok and p.returncode != 0:
        failures.append(f'sfftrace {" ".join(args)}: exit {p.returncode}: {p.stderr.strip()}')
    return p


def data(name):
    with open(os.path.join(tmp, name), 'rb') as f:
        return f.read()


def pic_window(name, x, y, w, h):
    d = data(name)
    width = d[0] | d[1] << 8
    return b''.join(d[4 + ((y + r) * width + x) * 3:4 + ((y + r) * width + x + w) * 3] for r in range(h))


feature = lambda n: os.path.join(a.shared, 'scenes', 'features', n)
spd = lambda n: os.path.join(a.shared, 'spd', n)
cases = [  # (name, scene, options)
    ('adaptive', a.scene, ['--samples', '2']),
    ('semi', a.scene, ['--samples', '2', '--antialias', 'semi']),
    ('fixed', a.scene, ['--samples', '1', '--antialias', 'fixed']),
    ('jitter', a.scene, ['--samples', '1', '--jitter', '--seed', '7']),
]
shared_cases = [  # the same, on the scenes of the reference data
    ('area_lights', feature('feat_light_extended.sff'), ['--samples', '1']),
    ('planar_light', feature('feat_light_planar.sff'), []),
    ('depth_of_field', feature('feat_opt_base.sff'), ['--aperture', '0.05', '--focal-distance', '9', '--samples', '1']),
    ('stereo', feature('feat_opt_base.sff'), ['--stereo', 'left', '--eye-separation', '0.5']),
    ('ambient', feature('feat_opt_ambient.sff'), ['--ambient-depth', '1', '--ambient-rays', '8']),
    ('ambient_cache', feature('feat_opt_ambient.sff'), ['--ambient-depth', '1', '--ambient-rays', '8', '--ambient-cache', '0.1']),
    ('rtrace_words', spd('1/balls.sff'), ['p2', 'l1', 'a1']),
    ('compat_rtrace', spd('1/gears.sff'), ['--compat', 'rtrace', '--samples', '1']),
    ('shadows_refractive', os.path.join(a.shared, 'scenes', 'demo.sff'), ['--shadows', 'refractive', 't2']),
]
skipped = ''
if os.path.isdir(a.shared):
    cases += shared_cases
else:
    # CI without the reference data still checks the bundled scene's option sets, and says so.
    skipped = f'; SKIPPED {len(shared_cases)} of {len(cases) + len(shared_cases)} option sets ({a.shared} is missing)'
    print(f'SKIPPED: {len(shared_cases)} option sets ({", ".join(c[0] for c in shared_cases)}): '
          f'their scenes are in the reference data, and {a.shared} is missing')
# The sanitizer builds (SFFTRACE_TEST_QUICK=1, .ci/setup.sh) check the code paths, not every
# option again: two option sets and the ambient cache (state carried along a band).
if os.environ.get('SFFTRACE_TEST_QUICK') == '1':
    cases = cases[:2] + [c for c in cases if c[0] == 'ambient_cache']
size = ['--size', '120x100']
for number, (name, scene, options) in enumerate(cases):
    words = [o for o in options if not o.startswith('-') and not o[0].isdigit()]
    opts = options + (['w120', 'h100'] if words else size)
    run('-q', *opts, scene, '-o', f'{name}.png', '--mask', f'{name}_mask.pic', '--raw', f'{name}_raw.pic')
    run('-q', *opts, scene, '-o', f'{name}.pic')
    run('-q', *opts, scene, '-o', f'{name}.ppm')
    run('-q', *opts, scene, '-o', f'{name}.exr')
    for n in (3, 7) if number < 3 else (3,):
        tiles = [f'{name}_{n}_{i}.exr' for i in range(n)]
        for i, tile in enumerate(tiles):
            run('-q', *opts, '--threads', str(1 + i % 2), '--tile', f'{i}/{n}', '--mask', 'm.pic',
                '--raw', 'r.pic', scene, '-o', tile)
        run('merge', '-o', f'{name}_{n}.png', '--mask', f'{name}_{n}_mask.pic', '--raw',
            f'{name}_{n}_raw.pic', *reversed(tiles))
        run('merge', '-o', f'{name}_{n}.pic', *tiles)
        run('merge', '-o', f'{name}_{n}.ppm', *tiles)
        run('merge', '-o', f'{name}_{n}.exr', *tiles)
        for merged, whole in ((f'{name}_{n}.png', f'{name}.png'), (f'{name}_{n}.pic', f'{name}.pic'),
                              (f'{name}_{n}.ppm', f'{name}.ppm'),
                              (f'{name}_{n}_mask.pic', f'{name}_mask.pic'),
                              (f'{name}_{n}_raw.pic', f'{name}_raw.pic')):
            if os.path.exists(os.path.join(tmp, merged)) and data(merged) != data(whole):
                failures.append(f'{name}: {merged} (merged from {n} tiles) differs from {whole}')
        d = run('diff', '--fail', '0', '--warn', '0', f'{name}.exr', f'{name}_{n}.exr', ok=False)
        if d.returncode != 0:
            failures.append(f'{name}: {name}_{n}.exr differs from the whole EXR:\n{d.stdout}')
    for x, y, w, h in ((0, 0, 120, 100), (37, 21, 50, 40), (119, 99, 1, 1), (5, 15, 110, 3)):
        run('-q', *opts, '--crop', f'{x},{y},{w},{h}', scene, '-o', 'crop.pic')
        if os.path.exists(os.path.join(tmp, 'crop.pic')):
            if data('crop.pic')[4:] != pic_window(f'{name}.pic', x, y, w, h):
                failures.append(f'{name}: --crop {x},{y},{w},{h} differs from the whole picture there')
            os.remove(os.path.join(tmp, 'crop.pic'))

# The bad cases of merge: an error naming the tile, and no image.
name = cases[0][0]
run('-q', *size, '--samples', '1', '--tile', '1/3', a.scene, '-o', 'other_options.exr')
other_scene = os.path.join(tmp, 'other.sff')
shutil.copyfile(a.scene, other_scene)
with open(other_scene, 'a') as f:
    f.write('\n')
run('-q', *size, '--samples', '2', '--tile', '1/3', other_scene, '-o', 'other_scene.exr')
# Tiles of different counts (each N's tiles indexed apart), and a crop: what is missing is the
# pixels' window.
run('-q', '--size', '16x4000', '--tile', '0/2', a.scene, '-o', 'half_of_2.exr')
run('-q', '--size', '16x4000', '--tile', '240/250', a.scene, '-o', 'tile_240_of_250.exr')
for part, file in ((['--tile', '3/4'], 'quarter_3.exr'), (['--crop', '0,64,60,36'], 'corner.exr')):
    run('-q', *size, *cases[0][2], *part, '--mask', 'm.pic', '--raw', 'r.pic', a.scene, '-o', file)
t = [f'{name}_3_{i}.exr' for i in range(3)]
for inputs, want in (([t[0], t[2]], 'tile 1 of 3 missing from the tiles given (first missing: '
                      'columns 0-119, rows 32-63)'),
                     (['half_of_2.exr', 'tile_240_of_250.exr'], 'pixels missing from the tiles '
                      'given (first missing: columns 0-15, rows 2000-3839)'),
                     ([t[0], 'quarter_3.exr'], 'pixels missing from the tiles given (first missing: '
                      'columns 0-119, rows 32-79)'),
                     ([t[0], t[1], 'corner.exr'], 'pixels missing from the tiles given (first '
                      'missing: columns 60-119, rows 64-99)'),
                     ([t[0], t[1], t[1], t[2]], f'{t[1]}: overlaps {t[1]}'),
                     ([t[0], 'other_options.exr', t[2]], 'other_options.exr: a tile of another render than '
                      f'{t[0]} (samples=1, not samples=2)'),
                     ([t[0], 'other_scene.exr', t[2]], 'other_scene.exr: a tile of another render than '
                      f'{t[0]} (the scene file)'),
                     ([t[0], f'{name}.png', t[2]], f'{name}.png: not a tile of sfftrace'),
                     ([t[0], 'nosuch.exr'], 'nosuch.exr: cannot read:')):
    p = run('merge', '-o', 'bad.png', *inputs, ok=False)
    if p.returncode == 0 or want not in p.stderr or os.path.exists(os.path.join(tmp, 'bad.png')):
        failures.append(f'merge {" ".join(inputs)}: exit {p.returncode}, {p.stderr.strip()!r} '
                        f'(want an error with {want!r} and no image)')
for args, want in ((['--tile', '3/3'], 'I counts from 0 to N - 1'), (['--tile', '0/9'], 'the image has 7 bands'),
                   (['--crop', '100,0,30,10'], 'leaves the 120x100 image'), (['--crop', '1,2,3'], 'is not X,Y,W,H')):
    p = run('-q', *size, *args, a.scene, '-o', 'bad.exr', ok=False)
    if p.returncode == 0 or want not in p.stderr:
        failures.append(f'{" ".join(args)}: exit {p.returncode}, {p.stderr.strip()!r} (want {want!r})')
p = run('-q', *size, '--tile', '0/2', '-', '-o', 'bad.exr', ok=False)
if p.returncode == 0 or 'not standard input' not in p.stderr:
    failures.append(f'--tile of standard input: {p.stderr.strip()!r}')

for f in failures:
    print('FAILED:', f)
print(f'{len(cases)} option sets, each whole against 3 tiles (the first 3 also 7) and 4 crops{skipped}; '
      f'{len(failures)} failure(s)')
if not failures:
    shutil.rmtree(tmp, ignore_errors=True)
sys.exit(1 if failures else 0)
