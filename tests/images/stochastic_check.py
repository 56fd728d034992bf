#!/usr/bin/env python3
"""Statistical comparison for pictures whose samples are random (jitter, area lights):
sfftrace cannot follow the reference's random sequence, so each manifest row is rendered with
two seeds, and the picture passes when (1) its mean per channel is within 0.5/255 of the
reference's and (2) the RMS difference of the 15x15-blurred pictures against the reference is
at most 1.25 times (plus 0.001) the one between the two seeds, i.e. within the noise floor.
Exits 77 (skipped) when the shared reference folder is absent."""
import argparse, os, re, subprocess, sys, tempfile

ap = argparse.ArgumentParser()
ap.add_argument('--shared', required=True)
ap.add_argument('--bin', required=True)
ap.add_argument('--manifest', required=True, help='relative to --shared')
ap.add_argument('--only', required=True)
a = ap.parse_args()
manifest = os.path.join(a.shared, a.manifest)
if not os.path.isfile(manifest):
    print(f'SKIPPED: reference pictures not found ({manifest}); put the shared folder beside the checkout')
    sys.exit(77)
tmp = tempfile.mkdtemp(prefix='stochastic-')

def run(*cmd, cwd=None):
    return subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, check=True).stdout

def blurred(path):
    out = os.path.join(tmp, os.path.basename(path) + '.blur.exr')
    run('oiiotool', path, '--blur', '15x15', '-o', out)
    return out

def rms(x, y):
    p = subprocess.run(['idiff', x, y], capture_output=True, text=True)
    return float(re.search(r'RMS error = ([0-9.e+-]+)', p.stdout).group(1))

def means(path):
    avg = re.search(r'Stats Avg: ([0-9. ]+)', run('oiiotool', path, '--printstats')).group(1)
    return [float(v) / 255.0 for v in avg.split()]

lines = [l.rstrip('\n').split('\t') for l in open(manifest)]
col = {n: i for i, n in enumerate(lines[0])}
root = a.shared
passed = failed = 0
for row in lines[1:]:
    png = row[col['png']]
    if png in ('-', '') or not re.search(a.only, png):
        continue
    scene = os.path.join(root, row[col['scene']])
    ref = os.path.join(os.path.dirname(manifest), png)
    renders = []
    for seed in (1, 2):
        out = os.path.join(tmp, f'{png}.{seed}.png')
        run(a.bin, '--quiet', '--check-finite', '--seed', str(seed), *row[col['options']].split(),
            os.path.basename(scene), out, cwd=os.path.dirname(scene))
        renders.append(out)
    b1, b2, bref = blurred(renders[0]), blurred(renders[1]), blurred(ref)
    floor, error = rms(b1, b2), rms(b1, bref)
    dmean = max(abs(x - y) for x, y in zip(means(renders[0]), means(ref)))
    ok = dmean <= 0.5 / 255 and error <= 1.25 * floor + 0.001
    print(f'{png}: {"match" if ok else "DIFFERS"} blurred rms={error:.5f} (noise floor {floor:.5f}) '
          f'mean diff={dmean * 255:.3f}/255')
    passed += ok
    failed += not ok
print(f'{passed} passed, {failed} failed')
sys.exit(0 if passed and not failed else 1)
