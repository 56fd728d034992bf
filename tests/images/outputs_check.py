#!/usr/bin/env python3
"""The reference's extra outputs: the background mask (B) and the raw corner image (R) of
feat_opt_base_p2_BR, written to a temporary folder and compared with the reference pictures
(idiff -fail 0.02 -failpercent 0.5; the mask's PIC-style file is read by this script).
Exits 77 (skipped) when the shared reference folder is absent."""
import argparse, os, subprocess, sys, tempfile

ap = argparse.ArgumentParser()
ap.add_argument('--shared', required=True)
ap.add_argument('--bin', required=True)
a = ap.parse_args()
features = os.path.join(a.shared, 'scenes', 'features')
refs = os.path.join(a.shared, 'reference', 'features')
if not os.path.isdir(refs):
    print(f'SKIPPED: reference pictures not found ({refs}); put the shared folder beside the checkout')
    sys.exit(77)
tmp = tempfile.mkdtemp(prefix='outputs-')
mask, raw, image = (os.path.join(tmp, n) for n in ('mask.msk', 'raw.pic', 'image.ppm'))
subprocess.run([a.bin, '--quiet', '--check-finite', 'w256', 'h256', 't2', 'p2', 'B' + mask, 'R' + raw, 'O1',
                'feat_opt_base.sff', image], cwd=features, check=True)

def pgm_from_mask(path):
    data = open(path, 'rb').read()
    w, h = data[0] | data[1] << 8, data[2] | data[3] << 8
    assert len(data) == 4 + w * h, f'{path}: {len(data)} bytes for {w}x{h}'
    out = path + '.pgm'
    open(out, 'wb').write(b'P5\n%d %d\n255\n' % (w, h) + data[4:])
    return out

def ppm_from_pic(path):
    data = open(path, 'rb').read()
    w, h = data[0] | data[1] << 8, data[2] | data[3] << 8
    assert len(data) == 4 + 3 * w * h, f'{path}: {len(data)} bytes for {w}x{h}'
    out = path + '.ppm'
    open(out, 'wb').write(b'P6\n%d %d\n255\n' % (w, h) + data[4:])
    return out

failed = 0
for ours, ref in ((pgm_from_mask(mask), 'feat_opt_base_p2_BR_mask.png'),
                  (ppm_from_pic(raw), 'feat_opt_base_p2_BR_raw.png'),
                  (image, 'feat_opt_base_p2_BR.png')):
    d = subprocess.run(['idiff', '-fail', '0.02', '-failpercent', '0.5', ours, os.path.join(refs, ref)],
                       capture_output=True, text=True)
    ok = d.returncode in (0, 1)
    failed += not ok
    print(f'{ref}: {"match" if ok else "DIFFERS"}\n{d.stdout.strip()}')
print(f'{3 - failed} passed, {failed} failed')
sys.exit(1 if failed else 0)
