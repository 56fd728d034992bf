#!/usr/bin/env python3
"""Renders every scene in scenes/ that has a golden image beside it (NAME.sff + NAME.options +
NAME.golden.png; the golden pictures were made by the reference rtrace) and compares with
idiff -fail 0.02 -failpercent 0.5; also checks that no pixel is NaN or infinite (sfftrace's
--check-finite, and the NaN and Inf counts of an EXR render). Each line of NAME.options is one set of options that must match the golden image."""
import argparse, glob, os, subprocess, sys, tempfile

ap = argparse.ArgumentParser()
ap.add_argument('--bin', required=True)
ap.add_argument('--scenes', required=True)
a = ap.parse_args()
tmp = tempfile.mkdtemp(prefix='golden-')
def check(name, scene, golden, opts):
    label = f'{name} [{" ".join(opts)}]'
    out = os.path.join(tmp, name + '.png')
    exr = os.path.join(tmp, name + '.exr')
    for target in (out, exr):
        p = subprocess.run([a.bin, '--quiet', '--check-finite'] + opts + [scene, target], capture_output=True, text=True)
        if p.returncode != 0:
            print(f'{label}: render failed: {p.stderr.strip()}')
            return False
    d = subprocess.run(['idiff', '-fail', '0.02', '-failpercent', '0.5', out, golden],
                       capture_output=True, text=True)
    stats = subprocess.run(['oiiotool', '--stats', exr], capture_output=True, text=True).stdout
    counts = [l for l in stats.splitlines() if 'NanCount' in l or 'InfCount' in l]
    nonfinite = len(counts) != 2 or any(set(l.split(':')[1].split()) != {'0'} for l in counts)
    if d.returncode not in (0, 1) or nonfinite:
        print(f'{label}: DIFFERS or has non-finite pixels\n{d.stdout}{chr(10).join(counts)}')
        return False
    print(f'{label}: match')
    return True


failed = checked = 0
for golden in sorted(glob.glob(os.path.join(a.scenes, '*.golden.png'))):
    name = os.path.basename(golden)[:-len('.golden.png')]
    scene = os.path.join(a.scenes, name + '.sff')
    for opts in (l.split() for l in open(os.path.join(a.scenes, name + '.options')) if l.strip()):
        checked += 1
        failed += not check(name, scene, golden, opts)
print(f'{checked - failed} passed, {failed} failed')
sys.exit(1 if failed or checked == 0 else 0)

