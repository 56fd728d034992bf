#!/usr/bin/env python3
"""`sfftrace diff` against OpenImageIO's own idiff: on generated pairs of images (8 to 40
pixels a side, 1, 3 and 4 channels, PNG, PPM, PIC, different sizes, differences placed at and
around the thresholds) both programs run with the same thresholds, and their exit codes and the
lines of their reports must be the same (sfftrace's "Sizes differ" line aside). Then what idiff
does not have: --json, --blur, --mask, -o/--scale, and the failure paths (missing, unreadable,
a folder, a mask of another size, a mistyped option), each exit 4 with the file and reason."""
import argparse, json, os, random, re, subprocess, sys, tempfile

ap = argparse.ArgumentParser()
ap.add_argument('--bin', required=True)
ap.add_argument('--idiff', default='idiff')
ap.add_argument('--cases', type=int, default=40)
a = ap.parse_args()
# The sanitizer builds (SFFTRACE_TEST_QUICK=1, .ci/setup.sh) check the code paths on fewer pairs.
if os.environ.get('SFFTRACE_TEST_QUICK') == '1':
    a.cases = min(a.cases, 8)
a.bin = os.path.abspath(a.bin)
tmp = tempfile.mkdtemp(prefix='diff-check-')
failures = []


def path(name):
    return os.path.join(tmp, name)


def write_ppm(name, w, h, rgb):
    with open(path(name), 'wb') as f:
        f.write(b'P6\n%d %d\n255\n' % (w, h) + bytes(rgb))


def write_pic(name, w, h, rgb):
    with open(path(name), 'wb') as f:
        f.write(bytes([w & 255, w >> 8, h & 255, h >> 8]) + bytes(rgb))


def oiiotool(*args):
    subprocess.run(['oiiotool', *args], check=True, capture_output=True)


def run(cmd):
    p = subprocess.run(cmd, cwd=tmp, capture_output=True, text=True, timeout=60)
    return p.returncode, p.stdout, p.stderr


def report_lines(text):
    return [l for l in text.splitlines() if not l.startswith('  Sizes differ')]


def noisy_pair(rng, w, h, w2, h2):
    base = [rng.randrange(256) for _ in range(w * h * 3)]
    other = []
    for y in range(h2):
        for x in range(w2):
            for c in range(3):
                v = base[(y * w + x) * 3 + c] if x < w and y < h else rng.randrange(256)
                if rng.random() < 0.3:
                    v = min(255, max(0, v + rng.choice([-12, -6, -5, -3, -1, 1, 2, 5, 6, 30])))
                other.append(v)
    return base, other


thresholds = [[], ['-fail', '0.02'], ['-fail', '0.02', '-failpercent', '10'],
              ['-fail', '0.01', '-failpercent', '50', '-warn', '0.004'],
              ['-fail', '0.05', '-failpercent', '100', '-warn', '0.01', '-warnpercent', '5'],
              ['-fail', '0.02', '-failpercent', '20', '-hardfail', '0.1'],
              ['-fail', '0.02', '-failpercent', '20', '-hardwarn', '0.05', '-warn', '0.001'],
              ['-fail', str(5 / 255), '-failpercent', '5'],  # exactly at one difference
              ['-fail', '0.001', '-allowfailures', '40'],
              ['-fail', '0.01', '-failrelative', '0.05', '-failpercent', '3'],
              ['-fail', '0.0001', '-warn', '0.0001']]
rng = random.Random(1993)
compared = 0
for case in range(a.cases):
    w, h = rng.randrange(8, 41), rng.randrange(8, 41)
    w2, h2 = (w, h) if case % 7 else (rng.randrange(8, 41), rng.randrange(8, 41))
    ref, img = noisy_pair(rng, w, h, w2, h2)
    write_ppm(f'r{case}.ppm', w, h, ref)
    write_ppm(f'i{case}.ppm', w2, h2, img)
    kind = case % 4
    if kind == 0:    # PPM as written
        r, i, ri, ii = (f'r{case}.ppm', f'i{case}.ppm') * 2
    elif kind == 1:  # PNG with alpha for the image (4 channels against 3)
        oiiotool(path(f'r{case}.ppm'), '-o', path(f'r{case}.png'))
        oiiotool(path(f'i{case}.ppm'), '--ch', 'R,G,B,A=1.0', '-d', 'uint8', '-o', path(f'i{case}.png'))
        r, i, ri, ii = (f'r{case}.png', f'i{case}.png') * 2
    elif kind == 2:  # one channel
        oiiotool(path(f'r{case}.ppm'), '--ch', 'R', '-o', path(f'r{case}g.png'))
        oiiotool(path(f'i{case}.ppm'), '--ch', 'R', '-o', path(f'i{case}g.png'))
        r, i, ri, ii = (f'r{case}g.png', f'i{case}g.png') * 2
    else:            # PIC for sfftrace, the same bytes as PPM for idiff
        write_pic(f'r{case}.pic', w, h, ref)
        write_pic(f'i{case}.pic', w2, h2, img)
        r, i, ri, ii = f'r{case}.pic', f'i{case}.pic', f'r{case}.ppm', f'i{case}.ppm'
    t = thresholds[case % len(thresholds)]
    irc, iout, ierr = run([a.idiff, *t, ri, ii])
    # Long spellings for half of the cases, idiff's own for the others.
    ours = [('-' + x if x.startswith('-') and case % 2 else x) for x in t]
    src, sout, serr = run([a.bin, 'diff', *ours, r, i])
    compared += 1
    iout = iout.replace(ri, r).replace(ii, i)
    if irc != src or report_lines(iout) != report_lines(sout):
        failures.append(f'case {case} ({" ".join(t)} {r} {i}): idiff exit {irc}, sfftrace {src}\n'
                        f'--- idiff\n{iout}--- sfftrace\n{sout}{serr}')
    if (w, h) != (w2, h2) and 'Sizes differ' not in sout:
        failures.append(f'case {case}: sizes differ but sfftrace does not say so:\n{sout}')

# --json: one line, the numbers of the report.
rc, out, err = run([a.bin, 'diff', '--json', '--fail', '0.02', 'r1.png', 'i1.png'])
try:
    j = json.loads(out)
    _, text, _ = run([a.bin, 'diff', '-v', '--fail', '0.02', 'r1.png', 'i1.png'])
    failed = int(re.search(r'(\d+) pixels \S+ over 0.02', text).group(1))
    if len(out.splitlines()) != 1 or j['exit'] != rc or j['failed'] != failed or \
            j['verdict'] not in ('pass', 'warning', 'failure'):
        failures.append(f'--json: {out!r} (exit {rc}, report says {failed} failed)')
except (ValueError, KeyError, AttributeError) as e:
    failures.append(f'--json: not the JSON expected ({e}): {out!r} {err}')

# --blur: noise that fails pixel by pixel matches once both are box-filtered.
rng = random.Random(7)
flat = [128] * (32 * 32 * 3)
noise = [128 + rng.choice([-20, 20]) for _ in flat]
write_ppm('flat.ppm', 32, 32, flat)
write_ppm('noise.ppm', 32, 32, noise)
rc_sharp = run([a.bin, 'diff', '--fail', '0.04', 'flat.ppm', 'noise.ppm'])[0]
rc_blur, out, _ = run([a.bin, 'diff', '--fail', '0.04', '--failpercent', '5', '--warn', '0.04',
                       '--warnpercent', '5', '--blur', '3', 'flat.ppm', 'noise.ppm'])
if rc_sharp != 2 or rc_blur != 0:
    failures.append(f'--blur: exit {rc_sharp} unblurred (want 2), {rc_blur} blurred (want 0): {out}')

# --mask: a difference under black passes, the same elsewhere fails; -o and --scale.
changed = list(flat)
for y in range(4, 8):
    for x in range(4, 8):
        changed[(y * 32 + x) * 3] = 200
mask = [255] * len(flat)
for y in range(2, 10):
    for x in range(2, 10):
        mask[(y * 32 + x) * 3:(y * 32 + x) * 3 + 3] = [0, 0, 0]
write_ppm('changed.ppm', 32, 32, changed)
write_ppm('mask.ppm', 32, 32, mask)
write_ppm('offmask.ppm', 32, 32, [255] * len(flat))
rc_in = run([a.bin, 'diff', '--mask', 'mask.ppm', 'flat.ppm', 'changed.ppm'])[0]
rc_off, _, _ = run([a.bin, 'diff', '--mask', 'offmask.ppm', '-o', 'difference.ppm', '--scale', '2',
                    'flat.ppm', 'changed.ppm'])
if rc_in != 0 or rc_off != 2:
    failures.append(f'--mask: exit {rc_in} with the change masked (want 0), {rc_off} unmasked (want 2)')
j = json.loads(run([a.bin, 'diff', '--json', '--mask', 'mask.ppm', 'flat.ppm', 'changed.ppm'])[1])
if j['masked'] != 64 or j['pixels'] != 32 * 32 - 64:
    failures.append(f'--mask: {j["masked"]} masked of {j["pixels"]} counted (want 64 of 960)')
try:
    d = open(path('difference.ppm'), 'rb').read()
    header = d.split(b'\n', 3)
    pixels = header[3]
    at = lambda x, y: pixels[(y * 32 + x) * 3:(y * 32 + x) * 3 + 3]
    if header[1] != b'32 32' or at(5, 5) != bytes([144, 0, 0]) or at(20, 20) != bytes([0, 0, 0]):
        failures.append(f'-o: difference {list(at(5, 5))} at (5, 5) (want 144 0 0: 72 x 2), '
                        f'{list(at(20, 20))} at (20, 20) (want 0 0 0)')
except (OSError, IndexError) as e:
    failures.append(f'-o: no difference image ({e})')

# Failure paths: exit 4, the file named with the system's reason.
open(path('text.png'), 'w').write('not an image\n')
os.mkdir(path('folder.png'))
write_ppm('small_mask.ppm', 8, 8, [0] * 192)
for args, want in ((['nosuch.png', 'flat.ppm'], 'nosuch.png: cannot read: No such file or directory'),
                   (['flat.ppm', 'nosuch.png'], 'nosuch.png: cannot read: No such file or directory'),
                   (['text.png', 'flat.ppm'], 'text.png: cannot read: '),
                   (['folder.png', 'flat.ppm'], 'folder.png: cannot read: Is a directory'),
                   (['--mask', 'small_mask.ppm', 'flat.ppm', 'flat.ppm'],
                    'small_mask.ppm: cannot read: the mask is 8 x 8, the reference 32 x 32'),
                   (['-o', 'nodir/d.png', 'flat.ppm', 'noise.ppm'], 'nodir/d.png: cannot write: '),
                   (['--failpercnt', '5', 'flat.ppm', 'flat.ppm'], 'did you mean --failpercent?'),
                   (['--fail', 'x', 'flat.ppm', 'flat.ppm'], "option --fail: 'x' is not a number"),
                   (['flat.ppm'], 'needs two images')):
    rc, out, err = run([a.bin, 'diff', *args])
    if rc != 4 or want not in err:
        failures.append(f'diff {" ".join(args)}: exit {rc} (want 4), stderr {err!r} (want {want!r})')
if os.listdir(tmp).count('nodir'):
    failures.append('-o into a missing folder created it')

for f in failures:
    print('FAILED:', f)
print(f'{compared} pairs compared with {a.idiff}; {len(failures)} failure(s)')
sys.exit(1 if failures else 0)
