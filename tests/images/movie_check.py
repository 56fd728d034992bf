#!/usr/bin/env python3
"""Movie mode (Me Ml Mu Ma M+): three eye points give three PIC frames one after another in
one file, each identical to a single render of the scene with that eye; numbered output names
give one file per frame; M+2 with three lines is an error with the file's line."""
import argparse, os, subprocess, sys, tempfile

ap = argparse.ArgumentParser()
ap.add_argument('--bin', required=True)
ap.add_argument('--scene', required=True)
a = ap.parse_args()
tmp = tempfile.mkdtemp(prefix='movie-')
eyes = ['0 -30 30', '10 -30 30', '20 -30 25']
open(os.path.join(tmp, 'eyes.txt'), 'w').write('\n'.join(eyes) + '\n')
lines = open(a.scene).read().split('\n')
run = lambda *args: subprocess.run([a.bin, '--quiet', '--check-finite', *args], cwd=tmp, capture_output=True, text=True)

failures = []
p = run('w32', 'h32', 'Meeyes.txt', a.scene, 'movie.pic')
movie = open(os.path.join(tmp, 'movie.pic'), 'rb').read() if p.returncode == 0 else b''
frame = 4 + 3 * 32 * 32
if len(movie) != 3 * frame:
    failures.append(f'movie.pic has {len(movie)} bytes, expected {3 * frame} ({p.stderr.strip()})')
for i, eye in enumerate(eyes):
    single = os.path.join(tmp, f'single{i}.sff')
    open(single, 'w').write('\n'.join([lines[0], eye] + lines[2:]))
    run('w32', 'h32', single, f'single{i}.pic')
    if open(os.path.join(tmp, f'single{i}.pic'), 'rb').read() != movie[i * frame:(i + 1) * frame]:
        failures.append(f'frame {i + 1} differs from the single render with eye {eye}')
run('--size', '32x32', '--movie-eye', 'eyes.txt', a.scene, '-o', 'f%02d.png')
for i in range(3):
    if not os.path.isfile(os.path.join(tmp, f'f{i + 1:02d}.png')):
        failures.append(f'numbered frame f{i + 1:02d}.png missing')
p = run('w32', 'h32', 'Meeyes.txt', 'M+2', a.scene, 'limited.pic')
if p.returncode == 0 or 'eyes.txt:3: too many movie frames' not in p.stderr:
    failures.append(f'M+2 with 3 frames: exit {p.returncode}, {p.stderr.strip()!r}')
if os.path.exists(os.path.join(tmp, 'limited.pic')):
    failures.append('a failed movie left limited.pic behind')
for f in failures:
    print(f)
print(f'{4 - min(4, len(failures))} passed, {len(failures)} failed')
sys.exit(1 if failures else 0)
