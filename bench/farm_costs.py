#!/usr/bin/env python3
"""What a farm costs on this machine (docs/farm.md, "Measured"): for SPD scenes at a size,

  phases   one whole render's read, build and render times (--stats, all threads);
  tile     one tile of --tiles: the read + build each task repeats, against its render time;
  split    2 tasks x 1 thread (sfftrace farm --engine local --jobs 2) against 1 render x 2
           threads, wall time, the merge included;
  merge    sfftrace merge of the --tiles tiles into PNG, wall time.

Every measurement runs --repeat times interleaved with the others and the median is printed.

    python3 bench/farm_costs.py --bin build/sfftrace --shared ../shared --size 1024 --repeat 3
"""
import argparse, os, re, shutil, statistics, subprocess, sys, tempfile, time

ap = argparse.ArgumentParser()
ap.add_argument('--bin', required=True)
ap.add_argument('--shared', required=True)
ap.add_argument('--scenes', default='balls,gears,tetra')
ap.add_argument('--size', type=int, default=1024)
ap.add_argument('--tiles', type=int, default=8)
ap.add_argument('--repeat', type=int, default=3)
a = ap.parse_args()
a.bin = os.path.abspath(a.bin)
tmp = tempfile.mkdtemp(prefix='farm-costs-')
size = ['--size', f'{a.size}x{a.size}']


def timed(args):
    t = time.perf_counter()
    p = subprocess.run([a.bin, *args], cwd=tmp, capture_output=True, text=True)
    if p.returncode != 0:
        sys.exit(f'sfftrace {" ".join(args)}: {p.stderr}')
    return time.perf_counter() - t, p.stdout


def phases(out):
    return {k: float(re.search(rf'time {k}\s+([0-9.]+)', out).group(1)) for k in ('read', 'build', 'render')}


print(f'{a.size}x{a.size}, {a.tiles} tiles, median of {a.repeat}, on {os.cpu_count()} cores')
print('scene | read s | build s | render s (2 threads) | tile: read+build / render (1 thread) | '
      '2 tasks x 1 thread s | 1 x 2 threads s | merge s')
for name in a.scenes.split(','):
    scene = os.path.join(a.shared, 'spd', 'default', name + '.sff')
    if not os.path.exists(scene):
        scene = os.path.join(a.shared, 'spd', '1', name + '.sff')
    runs = {k: [] for k in ('whole', 'tile', 'split', 'two', 'merge')}
    for _ in range(a.repeat):
        wall, out = timed(['-q', '--stats', *size, '--threads', '2', scene, '-o', 'whole.png'])
        runs['two'].append(wall)
        runs['whole'].append(phases(out))
        wall, out = timed(['-q', '--stats', *size, '--threads', '1', '--tile', f'1/{a.tiles}', scene,
                           '-o', 'tile.exr'])
        runs['tile'].append(phases(out))
        shutil.rmtree(os.path.join(tmp, 'farm.png.farm'), ignore_errors=True)
        wall, _ = timed(['farm', '--engine', 'local', '--jobs', '2', '--tiles', str(a.tiles), *size,
                         scene, '-o', 'farm.png'])
        runs['split'].append(wall)
        tiles = sorted(os.path.join(tmp, 'farm.png.farm', f) for f in os.listdir(os.path.join(tmp, 'farm.png.farm'))
                       if f.endswith('.exr'))
        wall, _ = timed(['merge', '-q', '-o', 'merged.png', *tiles])
        runs['merge'].append(wall)
    med = lambda xs: statistics.median(xs)
    whole = {k: med([r[k] for r in runs['whole']]) for k in ('read', 'build', 'render')}
    tile = {k: med([r[k] for r in runs['tile']]) for k in ('read', 'build', 'render')}
    print(f'{name} | {whole["read"]:.3f} | {whole["build"]:.3f} | {whole["render"]:.3f} | '
          f'{tile["read"] + tile["build"]:.3f} / {tile["render"]:.3f} | {med(runs["split"]):.2f} | '
          f'{med(runs["two"]):.2f} | {med(runs["merge"]):.2f}')
shutil.rmtree(tmp, ignore_errors=True)
