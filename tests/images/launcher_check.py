#!/usr/bin/env python3
"""The sfftrace launcher: it starts sfftrace-render from its own directory with the arguments
unchanged, adds glibc.malloc.hugetlb=1 to GLIBC_TUNABLES where the kernel gives huge pages on
request (and only there) and glibc.malloc.top_pad=33554432 everywhere, keeps each tunable that
GLIBC_TUNABLES already names, and without the renderer beside it fails with exit 127 and the path
it looked for."""
import argparse, os, shutil, stat, subprocess, sys, tempfile

ap = argparse.ArgumentParser()
ap.add_argument('--bin', required=True)
a = ap.parse_args()
tmp = tempfile.mkdtemp(prefix='launcher-')
launcher = os.path.join(tmp, 'sfftrace')
shutil.copy(a.bin, launcher)
try:
    modes = open('/sys/kernel/mm/transparent_hugepage/enabled').read()
except OSError:
    modes = ''
on_request = '[madvise]' in modes

failures = []


def run(env_tunables):
    env = {k: v for k, v in os.environ.items() if k != 'GLIBC_TUNABLES'}
    if env_tunables is not None:
        env['GLIBC_TUNABLES'] = env_tunables
    return subprocess.run([launcher, 'w64', 'a b', '--size', '16x16'], env=env,
                          capture_output=True, text=True)


p = run(None)
if p.returncode != 127 or 'cannot start ' + os.path.join(tmp, 'sfftrace-render') not in p.stderr:
    failures.append(f'no renderer: exit {p.returncode}, {p.stderr.strip()!r}')

# A stand-in renderer that reports what it was given.
fake = os.path.join(tmp, 'sfftrace-render')
with open(fake, 'w') as f:
    f.write('#!/bin/sh\nprintf "%s|" "$@"\necho "tunables=${GLIBC_TUNABLES-unset}"\n')
os.chmod(fake, os.stat(fake).st_mode | stat.S_IXUSR)
huge = ':glibc.malloc.hugetlb=1' if on_request else ''
pad = ':glibc.malloc.top_pad=33554432'
cases = [
    (None, (huge + pad)[1:]),
    ('glibc.malloc.check=0', 'glibc.malloc.check=0' + huge + pad),
    ('glibc.malloc.hugetlb=0', 'glibc.malloc.hugetlb=0' + pad),
    ('glibc.malloc.top_pad=0', 'glibc.malloc.top_pad=0' + huge),
]
for given, expected in cases:
    p = run(given)
    want = f'w64|a b|--size|16x16|tunables={expected}'
    if p.returncode != 0 or p.stdout.strip() != want:
        failures.append(f'GLIBC_TUNABLES={given}: exit {p.returncode}, got {p.stdout.strip()!r}, '
                        f'expected {want!r}')

shutil.rmtree(tmp)
for f in failures:
    print(f)
print(f'{5 - min(5, len(failures))} passed, {len(failures)} failed '
      f'(huge pages on request: {on_request})')
sys.exit(1 if failures else 0)
