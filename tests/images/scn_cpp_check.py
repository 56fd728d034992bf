#!/usr/bin/env python3
"""The SCN preprocessor from the command line: a missing program is a clear error (exit 1, no
image); --cpp=PROGRAM runs that program on the file and on standard input; with cpp installed,
#define/#include scenes render the same from a file, from standard input and with the C word,
and an error in an included file names that file and its line. The checks that need cpp are
left out (and say so) where it is not installed."""
import argparse, os, shutil, subprocess, sys, tempfile

ap = argparse.ArgumentParser()
ap.add_argument('--bin', required=True)
a = ap.parse_args()
tmp = tempfile.mkdtemp(prefix='scn-cpp-')
def write(name, text):
    path = os.path.join(tmp, name)
    os.makedirs(os.path.dirname(path), exist_ok=True)
    open(path, 'w').write(text)
def run(*args, stdin=None, env=None):
    return subprocess.run([os.path.abspath(a.bin), '--quiet', '--size', '32x32', *args], cwd=tmp,
                          input=stdin, capture_output=True, env=env)
def image(name):
    path = os.path.join(tmp, name)
    return open(path, 'rb').read() if os.path.exists(path) else None

view = 'eye 0 0 10 look 0 0 0 fov 30\nlight point 0 5 5\n'
write('plain.scn', view + 'surface matte red\nsphere 0 0 0 1.5\n')
write('macro.scn', '#define R 1.5\n#include "sub/part.scn"\n' + view + 'sphere 0 0 0 R\n')
write('sub/part.scn', '/* the surface */\nsurface matte red\n')
write('bad.scn', '#include "sub/bad.scn"\n' + view + 'sphere 0 0 0 1\n')
write('sub/bad.scn', 'surface matte red\n\nsphere 0 0 @\n')
failures, checks, skipped = [], 0, 0
def check(ok, what):
    global checks
    checks += 1
    if not ok:
        failures.append(what)

p = run('--cpp=/nonexistent/cpp-missing', 'macro.scn', 'a.ppm')
check(p.returncode == 1 and b'cannot run the preprocessor "/nonexistent/cpp-missing": No such '
      b'file or directory' in p.stderr and image('a.ppm') is None,
      f'missing --cpp program: exit {p.returncode}, {p.stderr!r}')
empty = os.path.join(tmp, 'empty-path')
os.makedirs(empty)
p = run('macro.scn', 'b.ppm', env=dict(os.environ, PATH=empty))
check(p.returncode == 1 and b'macro.scn:1: #define needs the C preprocessor, but "cpp" could '
      b'not be run' in p.stderr, f'automatic cpp with none on PATH: exit {p.returncode}, {p.stderr!r}')
cat = shutil.which('cat')
if cat:
    run('plain.scn', 'direct.ppm')
    p = run(f'--cpp={cat}', 'plain.scn', 'cat.ppm')
    check(p.returncode == 0 and image('cat.ppm') == image('direct.ppm') is not None,
          f'--cpp=cat on a file: exit {p.returncode}, {p.stderr!r}')
    p = run(f'--cpp={cat}', '--format', 'scn', '-', 'catin.ppm',
            stdin=open(os.path.join(tmp, 'plain.scn'), 'rb').read())
    check(p.returncode == 0 and image('catin.ppm') == image('direct.ppm'),
          f'--cpp=cat on standard input: exit {p.returncode}, {p.stderr!r}')
p = run('C', 'w32', os.path.join(os.path.dirname(os.path.abspath(__file__)), 'missing.sff'),
        'd.ppm')
check(p.returncode == 1 and b'apply to SCN scenes' in p.stderr,
      f'C with an SFF scene: exit {p.returncode}, {p.stderr!r}')

if shutil.which('cpp'):
    p = run('macro.scn', 'macro.ppm')
    check(p.returncode == 0 and image('macro.ppm') == image('direct.ppm') is not None,
          f'#define/#include scene: exit {p.returncode}, {p.stderr!r}')
    p = run('--format', 'scn', '-', 'stdin.ppm', stdin=open(os.path.join(tmp, 'macro.scn'), 'rb').read())
    check(p.returncode == 0 and image('stdin.ppm') == image('macro.ppm'),
          f'standard input: exit {p.returncode}, {p.stderr!r}')
    write('macro_noext', open(os.path.join(tmp, 'macro.scn')).read())
    p = run('C', 'w32', 'macro_noext', 'word.ppm')
    check(p.returncode == 0 and image('word.ppm') == image('macro.ppm'),
          f'C with a scene of no extension: exit {p.returncode}, {p.stderr!r}')
    p = run('bad.scn', 'bad.ppm')
    check(p.returncode == 1 and p.stderr.startswith(b'sub/bad.scn:3: col 12: parse error at "@"'),
          f'error in an included file: exit {p.returncode}, {p.stderr!r}')
    p = run('--no-scn-cpp', 'macro.scn', 'off.ppm')
    check(p.returncode == 1 and b'macro.scn:5: col 14: parse error at "R"' in p.stderr,
          f'--no-scn-cpp: exit {p.returncode}, {p.stderr!r}')
else:
    skipped = 5
    print('cpp is not installed: the 5 checks that need it are left out')
for f in failures:
    print(f)
print(f'{checks - len(failures)} passed, {len(failures)} failed, {skipped} left out')
sys.exit(1 if failures else 0)
