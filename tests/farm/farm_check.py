#!/usr/bin/env python3
"""sfftrace farm on a real Slurm cluster (a throw-away one on loopback, slurm_cluster.py) and on
this machine (its own pool of processes, and GNU parallel where installed): a picture as tiles
and a movie as frame batches (numbered PNG files, and one PIC file) give the very bytes of local
whole renders; a failing tile or frame batch fails `--wait` with the task named and nothing
merged; the same command again runs only the missing task and completes the picture. On this
machine: a re-run after an option, a movie file or an output changed renders again exactly the
parts that changed and gives the bytes of a fresh whole render; --dry-run prints the tasks and
the merge, with every file named by its absolute path, and runs and creates nothing. The
cluster is stopped with no process left (client commands included), also when a check fails.
Exit 77 (skipped) where Slurm cannot run."""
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


def write_eyes(name, shift):
    with open(os.path.join(tmp, name), 'w') as f:
        f.write(''.join(f'{i * 3 + shift} {30 + i} 81\n' for i in range(5)))


def tasks_run(p, want, what):
    """That the farm's output says it ran `want` ('3 of 3')."""
    if f'{want} task(s)' not in p.stdout:
        failures.append(f'{what}: not {want} task(s) run: {p.stdout.strip()!r}')


write_eyes('eyes.txt', 0)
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

    # A frame batch that fails (its part file cannot be written): nothing merged.
    os.makedirs(os.path.join(tmp, e + 'bad_movie.pic.farm', 'frames-3-4.pic'))
    p = run([*farm, '--wait', '--frames-per-task', '2', *render, *movie, a.scene,
             '-o', e + 'bad_movie.pic'], env, ok=False)
    if p.returncode == 0 or 'frames 3-4 failed' not in p.stderr or \
            os.path.exists(os.path.join(tmp, e + 'bad_movie.pic')):
        failures.append(f'{engine}: a failing frame batch: exit {p.returncode}, {p.stderr.strip()!r} '
                        '(want a failure naming frames 3-4, and no movie file)')


def stale_checks():
    """A re-run renders again what a changed setting changes, and the result is a fresh render's."""
    farm = ['farm', '--engine', 'local']
    # A movie in one file, then the same with another option.
    run([*farm, '--frames-per-task', '2', *render, *movie, a.scene, '-o', 'st_movie.pic'])
    run(['-q', *render, '--samples', '2', *movie, a.scene, '-o', 'whole_movie_p2.pic'])
    p = run([*farm, '--frames-per-task', '2', *render, '--samples', '2', *movie, a.scene,
             '-o', 'st_movie.pic'])
    tasks_run(p, '3 of 3', 'a movie in one file after --samples changed')
    same('st_movie.pic', 'whole_movie_p2.pic', 'a movie in one file after --samples changed')
    # Numbered frames, then the same after the movie file changed, then after a frame's file
    # was deleted, then unchanged.
    write_eyes('eyes2.txt', 0)
    eyes2 = ['--movie-eye', 'eyes2.txt']
    run([*farm, '--frames-per-task', '2', *render, *eyes2, a.scene, '-o', 'st%d.png'])
    write_eyes('eyes2.txt', 1)
    run(['-q', *render, *eyes2, a.scene, '-o', 'whole_eyes2_%d.png'])
    p = run([*farm, '--frames-per-task', '2', *render, *eyes2, a.scene, '-o', 'st%d.png'])
    tasks_run(p, '3 of 3', 'numbered frames after the movie file changed')
    os.remove(os.path.join(tmp, 'st3.png'))
    p = run([*farm, '--frames-per-task', '2', *render, *eyes2, a.scene, '-o', 'st%d.png'])
    tasks_run(p, '1 of 3', 'numbered frames after frame 3 was deleted')
    for i in range(1, 6):
        same(f'st{i}.png', f'whole_eyes2_{i}.png', f'numbered frame {i} after the changes')
    p = run([*farm, '--frames-per-task', '2', *render, *eyes2, a.scene, '-o', 'st%d.png'])
    tasks_run(p, '0 of 3', 'numbered frames, nothing changed')
    if not os.path.isdir(os.path.join(tmp, 'st.png.farm')):
        failures.append('the default work folder of st%d.png is not st.png.farm')
    # Tiles, then the same with a mask.
    run([*farm, '--tiles', '4', *render, a.scene, '-o', 'st.png'])
    p = run([*farm, '--tiles', '4', *render, a.scene, '-o', 'st.png', '--mask', 'st_mask.pic'])
    tasks_run(p, '4 of 4', 'tiles after --mask was added')
    same('st.png', 'whole.png', 'tiles after --mask was added')
    same('st_mask.pic', 'whole_mask.pic', 'the mask of tiles after --mask was added')


def dry_run_checks():
    """--dry-run prints the tasks (every file absolute) and the merge, and runs nothing."""
    shutil.copyfile(a.scene, os.path.join(tmp, 'rel.sff'))
    for engine, want in (('local', ["'--tile' '1/2'", "'merge'", " 2> "]),
                         ('slurm', ['#SBATCH --output=', "'sbatch' '--parsable' '--array=0,1'",
                                    '--dependency=afterok:ARRAY_ID'])):
        p = run(['farm', '--engine', engine, '--dry-run', '--tiles', '2', *render, 'rel.sff',
                 '-o', 'dry.png', '--mask', 'dry_mask.pic'])
        want += [f"'{tmp}/{f}'" for f in ('rel.sff', 'dry.png', 'dry_mask.pic')]
        missing = [w for w in want if w not in p.stdout]
        made = [f for f in ('dry.png', 'dry.png.farm', 'dry_mask.pic') if os.path.exists(os.path.join(tmp, f))]
        if missing or made or "'rel.sff'" in p.stdout:
            failures.append(f'{engine} --dry-run: lacks {missing}, made {made}: {p.stdout[-900:]!r}')
    # rtrace's words: the scene, the image and the movie file (Me) absolute too.
    p = run(['farm', '--engine', 'slurm', '--dry-run', '--frames-per-task', '2', 'w160', 'h120',
             'Meeyes.txt', 'rel.sff', 'dry%d.pic'])
    want = [f"'Me{tmp}/eyes.txt'", f"'{tmp}/rel.sff'", f"'{tmp}/dry%d.pic'"]
    missing = [w for w in want if w not in p.stdout]
    if missing or os.path.exists(os.path.join(tmp, 'dry.pic.farm')):
        failures.append(f'slurm --dry-run of rtrace words: lacks {missing}: {p.stdout[-900:]!r}')


try:
    farm_checks('local', None, 'pool')
    if shutil.which('parallel'):
        farm_checks('local', None, 'parallel')
    else:
        print('note: GNU parallel is not installed; the local farm ran with its own pool only')
    stale_checks()
    dry_run_checks()
    try:
        with SlurmCluster() as cluster:
            farm_checks('slurm', cluster.env)
            if failures:
                print(cluster.logs())
            left = cluster
        if left.leftover_processes() or left.client_processes():
            failures.append('processes left after the cluster stopped: '
                            f'{left.leftover_processes() + left.client_processes()}')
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
