#!/usr/bin/env python3
"""sfftrace farm on a real Slurm cluster (a throw-away one on loopback, slurm_cluster.py) and on
this machine (its own pool of processes, and GNU parallel where installed): a picture as tiles and a movie as frame batches (numbered PNG files, and one PIC
file) give the very bytes of local whole renders; a failing task fails `--wait` with the task
named and nothing merged; the same command again runs only the missing task and completes the
picture; --dry-run submits nothing. The cluster is stopped with no process left, also when a
check fails. Exit 77 (skipped) where Slurm cannot run."""
import argparse, os, re, shutil, subprocess, sys, tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from slurm_cluster import SlurmCluster, SlurmUnavailable  # noqa: E402

ap = argparse.ArgumentParser()
ap.add_argument('--bin', required=True)
ap.add_argument('--scene', required=True)
a = ap.parse_args()
a.bin, a.scene = os.path.abspath(a.bin), os.path.abspath(a.scene)
tmp = tempfile.mkdtemp(prefix='farm-check-')
failures = []
render = ['--size', '160x120', '--samples', '1']


def run(args, env=None, ok=True):
    p = subprocess.run([a.bin, *args], cwd=tmp, env=env, capture_output=True, text=True, timeout=300)
    if ok and p.returncode != 0:
        failures.append(f'sfftrace {" ".join(args)}: exit {p.returncode}\n{p.stdout}{p.stderr}')
    return p


def same(x, y, what):
    if not (os.path.isfile(os.path.join(tmp, x)) and os.path.isfile(os.path.join(tmp, y))) or \
            open(os.path.join(tmp, x), 'rb').read() != open(os.path.join(tmp, y), 'rb').read():
        failures.append(f'{what}: {x} is not {y}')


with open(os.path.join(tmp, 'eyes.txt'), 'w') as f:
    f.write(''.join(f'{i * 3} {30 + i} 81\n' for i in range(5)))
movie = ['--movie-eye', os.path.join(tmp, 'eyes.txt')]
run(['-q', *render, a.scene, '-o', 'whole.png', '--mask', 'whole_mask.pic'])
run(['-q', *render, *movie, a.scene, '-o', 'whole%d.png'])
run(['-q', *render, *movie, a.scene, '-o', 'whole_movie.pic'])


def farm_checks(engine, env, runner=None):
    e = f'{engine}_{runner}_' if runner else f'{engine}_'
    farm = ['farm', '--engine', engine] + (['--runner', runner] if runner else [])
    run([*farm, '--wait', '--tiles', '4', *render, a.scene, '-o', e + 'tiles.png',
         '--mask', e + 'mask.pic'], env)
    same(e + 'tiles.png', 'whole.png', f'{engine}: 4 tiles')
    same(e + 'mask.pic', 'whole_mask.pic', f'{engine}: the mask of 4 tiles')
    run([*farm, '--wait', '--frames-per-task', '2', *render, *movie, a.scene,
         '-o', e + 'frame%d.png'], env)
    for i in range(1, 6):
        same(f'{e}frame{i}.png', f'whole{i}.png', f'{engine}: movie frame {i} (batches of 2)')
    run([*farm, '--wait', '--frames-per-task', '3', *render, *movie, a.scene,
         '-o', e + 'movie.pic'], env)
    same(e + 'movie.pic', 'whole_movie.pic', f'{engine}: a movie in one PIC file (batches of 3)')

    # A task that fails (its tile's file cannot be written: a folder stands there).
    work = os.path.join(tmp, e + 'retry.png.farm')
    os.makedirs(os.path.join(work, 'tile-2-of-4.exr'))
    p = run([*farm, '--wait', '--tiles', '4', *render, a.scene, '-o', e + 'retry.png'],
            env, ok=False)
    if p.returncode == 0 or 'tile 2/4 failed' not in p.stderr or os.path.exists(os.path.join(tmp, e + 'retry.png')):
        failures.append(f'{engine}: a failing task: exit {p.returncode}, {p.stderr.strip()!r} '
                        '(want a failure naming tile 2/4, and no picture)')
    os.rmdir(os.path.join(work, 'tile-2-of-4.exr'))
    stamps = {f: os.stat(os.path.join(work, f)).st_mtime_ns for f in os.listdir(work) if f.endswith('.exr')}
    p = run([*farm, '--wait', '--tiles', '4', *render, a.scene, '-o', e + 'retry.png'], env)
    if engine == 'local' and '1 of 4 task(s)' not in p.stdout or engine == 'slurm' and '1 of 4 task(s)' not in p.stdout:
        failures.append(f'{engine}: the run after the failure did not run just the missing task: {p.stdout!r}')
    for f, t in stamps.items():
        if os.stat(os.path.join(work, f)).st_mtime_ns != t:
            failures.append(f'{engine}: the run after the failure rendered {f} again')
    same(e + 'retry.png', 'whole.png', f'{engine}: the picture completed after the failure')


try:
    farm_checks('local', None, 'pool')
    if shutil.which('parallel'):
        farm_checks('local', None, 'parallel')
    else:
        print('note: GNU parallel is not installed; the local farm ran with its own pool only')
    p = run(['farm', '--engine', 'slurm', '--dry-run', '--tiles', '2', *render, a.scene, '-o', 'dry.png'])
    if '#SBATCH --output=' not in p.stdout or "'sbatch' '--parsable' '--array=0,1'" not in p.stdout or \
            '--dependency=afterok:ARRAY_ID' not in p.stdout or os.path.exists(os.path.join(tmp, 'dry.png.farm')):
        failures.append(f'--dry-run: {p.stdout[-600:]!r}')
    try:
        with SlurmCluster() as cluster:
            farm_checks('slurm', cluster.env)
            if failures:
                print(cluster.logs())
            left = cluster
        if left.leftover_processes():
            failures.append(f'processes left after the cluster stopped: {left.leftover_processes()}')
    except SlurmUnavailable as e:
        print(f'SKIPPED (the slurm checks): {e}')
        if not failures:
            sys.exit(77)
finally:
    for f in failures:
        print('FAILED:', f)
    print(f'farm checks: {len(failures)} failure(s) (in {tmp})')
    if not failures:
        shutil.rmtree(tmp, ignore_errors=True)
sys.exit(1 if failures else 0)
