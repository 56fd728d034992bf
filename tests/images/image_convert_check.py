#!/usr/bin/env python3
"""`sfftrace convert` and what EXR files say: a render written as EXR and converted to PNG and
PIC gives the bytes the same render writes to PNG and PIC; the EXR carries the attribute
sfftrace:values that says its values are display values, not linear light (read back with
OpenImageIO's oiiotool); a missing input and an unwritable output fail with the file's name
and no file left."""
import argparse, os, subprocess, sys, tempfile

ap = argparse.ArgumentParser()
ap.add_argument('--bin', required=True)
ap.add_argument('--scene', required=True)
a = ap.parse_args()
a.bin, a.scene = os.path.abspath(a.bin), os.path.abspath(a.scene)
tmp = tempfile.mkdtemp(prefix='convert-')
failures = []


def run(*args, ok=True):
    p = subprocess.run([a.bin, *args], cwd=tmp, capture_output=True, text=True, timeout=120)
    if ok and p.returncode != 0:
        sys.exit(f'FAILED: sfftrace {" ".join(args)}: exit {p.returncode}: {p.stderr}')
    return p


def data(name):
    return open(os.path.join(tmp, name), 'rb').read()


for ext in ('exr', 'png', 'pic'):
    run('-q', '--size', '96x64', a.scene, '-o', 'render.' + ext)
run('convert', 'render.exr', 'from_exr.png')
run('convert', 'render.exr', 'from_exr.pic')
run('convert', 'render.pic', 'from_pic.png')
for got, want in (('from_exr.png', 'render.png'), ('from_exr.pic', 'render.pic'),
                  ('from_pic.png', 'render.png')):
    if data(got) != data(want):
        failures.append(f'{got} differs from {want}')
info = subprocess.run(['oiiotool', '--info', '-v', os.path.join(tmp, 'render.exr')],
                      capture_output=True, text=True).stdout
if 'sfftrace:values' not in info or 'not linear light' not in info:
    failures.append('render.exr does not say what its values are:\n' + info)
p = run('convert', 'missing.pic', 'x.png', ok=False)
if p.returncode != 1 or 'missing.pic' not in p.stderr:
    failures.append(f'missing input: exit {p.returncode}, {p.stderr!r}')
p = run('convert', 'render.pic', 'nodir/x.png', ok=False)
if p.returncode != 1 or 'nodir/x.png: cannot write: No such file or directory' not in p.stderr:
    failures.append(f'unwritable output: exit {p.returncode}, {p.stderr!r}')
left = sorted(n for n in os.listdir(tmp) if n.startswith('x.') or n.startswith('.sfftrace'))
if left:
    failures.append(f'files left behind: {left}')
if failures:
    print('\n'.join('FAILED: ' + f for f in failures))
    sys.exit(1)
print('convert: EXR -> PNG/PIC and PIC -> PNG byte-identical to the renders; EXR tagged; errors name the file')
