#!/usr/bin/env python3
"""--to-sff: every scene given is converted to SFF, and the converted file renders to the same
bytes as the original (64x64 with sfftrace's own defaults; the unit tests check the round
trip field by field)."""
import argparse, os, subprocess, sys, tempfile

ap = argparse.ArgumentParser()
ap.add_argument('--bin', required=True)
ap.add_argument('scenes', nargs='+')
a = ap.parse_args()
tmp = tempfile.mkdtemp(prefix='convert-')
failed = checked = 0
for scene in a.scenes:
    if not os.path.isfile(scene):
        continue
    checked += 1
    name = os.path.basename(scene)
    converted = os.path.join(tmp, name + '.sff')
    original, again = os.path.join(tmp, name + '.a.pic'), os.path.join(tmp, name + '.b.pic')
    steps = [[a.bin, scene, '--to-sff', converted],
             [a.bin, '--quiet', '--check-finite', '--size', '64x64', scene, '-o', original],
             [a.bin, '--quiet', '--check-finite', '--size', '64x64', converted, '-o', again]]
    err = next((p.stderr for p in (subprocess.run(s, capture_output=True, text=True,
                                                   cwd=os.path.dirname(os.path.abspath(scene)))
                                   for s in steps) if p.returncode != 0), None)
    same = err is None and open(original, 'rb').read() == open(again, 'rb').read()
    failed += not same
    print(f'{name}: {"same picture" if same else "DIFFERS " + (err or "").strip()}')
print(f'{checked - failed} passed, {failed} failed')
sys.exit(1 if failed or checked == 0 else 0)
