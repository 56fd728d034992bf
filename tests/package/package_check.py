#!/usr/bin/env python3
"""sfftrace's CMake package as a user meets it. The build is installed into a temporary prefix;
examples/ctest-suite (a copy) is configured against the installed package (CMAKE_PREFIX_PATH)
and against the build tree (sfftrace_DIR) and its tests pass. Then, in the copy: a wrong
reference fails the test (with CDash's image lines, result.json and the images left in
sfftrace-images/<test>/), `sfftrace report` shows it first, with its images, and headless
Chromium decodes every image of the page; SFFTRACE_TEST_UPDATE=1 rewrites that reference and
no other; a missing reference fails with a message naming SFFTRACE_TEST_UPDATE, which creates
it. Updating fails the tests that wrote a reference, naming the file. A diff exiting otherwise
than it reports fails the test with both. A project of failure cases (an unreadable reference,
a reference of another size, a missing scene, a scene with an error) fails each test with its
message, never passes one; a project of the thresholds, masks and alternates gives each its
verdict, and the update switch leaves a reference alone when the mask is at fault; bad
arguments to sfftrace_add_image_test and a wrong major version stop the configuration."""
import argparse, filecmp, glob, json, os, re, shutil, subprocess, sys, tempfile

ap = argparse.ArgumentParser()
ap.add_argument('--build', required=True, help='the build tree of sfftrace')
ap.add_argument('--source', required=True, help='the source tree of sfftrace')
ap.add_argument('--chromium', default=shutil.which('chromium') or '')
a = ap.parse_args()
tmp = tempfile.mkdtemp(prefix='package-check-')
prefix = os.path.join(tmp, 'prefix')
failures = []


def run(cmd, cwd=None, env=None, timeout=600):
    p = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, timeout=timeout,
                       env=dict(os.environ, **(env or {})))
    return p.returncode, p.stdout + p.stderr


def must(cmd, **kw):
    rc, out = run(cmd, **kw)
    if rc != 0:
        sys.exit(f'FAILED: {" ".join(cmd)}: exit {rc}\n{out}')
    return out


def ctest(build, *args, env=None):
    return run(['ctest', '--test-dir', build, '--output-on-failure', *args], env=env)


def configure(source, build, *defines):
    return run(['cmake', '-S', source, '-B', build, *defines])


def result(build, name):
    with open(os.path.join(build, 'sfftrace-images', name, 'result.json')) as f:
        return json.load(f)


# The installed package.
must(['cmake', '--install', a.build, '--prefix', prefix])
package_dir = os.path.join(prefix, 'lib', 'cmake', 'sfftrace')
for name in ('sfftraceConfig.cmake', 'sfftraceConfigVersion.cmake', 'sfftraceTargets.cmake',
             'sfftraceImageTest.cmake', 'sfftraceRunImageTest.cmake'):
    if not os.path.isfile(os.path.join(package_dir, name)):
        failures.append(f'not installed: lib/cmake/sfftrace/{name}')
for name in ('bin/sfftrace', 'bin/sfftrace-render', 'lib/sfftrace/libsfftrace_oiio.so',
             'share/man/man1/sfftrace.1.gz'):
    if not os.path.isfile(os.path.join(prefix, name)):
        failures.append(f'not installed: {name}')

# The example suite, from the install prefix and from the build tree.
suite = os.path.join(tmp, 'suite')
shutil.copytree(os.path.join(a.source, 'examples', 'ctest-suite'), suite)
original = {f: open(os.path.join(suite, 'references', f), 'rb').read()
            for f in os.listdir(os.path.join(suite, 'references'))}
installed = os.path.join(tmp, 'suite-installed')
rc, out = configure(suite, installed, f'-DCMAKE_PREFIX_PATH={prefix}')
if rc != 0:
    sys.exit(f'FAILED: the example does not configure against the installed package:\n{out}')
cache = open(os.path.join(installed, 'CMakeCache.txt')).read()
if f'sfftrace_DIR:PATH={package_dir}' not in cache:
    failures.append(f'the example did not find the installed package ({package_dir})')
rc, out = ctest(installed)
if rc != 0 or '100% tests passed, 0 tests failed out of 4' not in out:
    failures.append(f'the example suite (installed package) does not pass:\n{out}')
either = result(installed, 'spheres_either_model')
if either['matched'] != os.path.join(suite, 'references', 'spheres.png') or \
        'matches the alternate' not in either['message']:
    failures.append('spheres_either_model does not say that the alternate matched')
# A diff that exits otherwise than its report says (as when a sanitizer dies at exit) gives no
# verdict: the test fails and says why, where it once took exit 1 for a warning, so a match.
sfftrace = os.path.join(prefix, 'bin', 'sfftrace')
wrapper = os.path.join(tmp, 'exits-otherwise')
with open(wrapper, 'w') as f:
    f.write(f'#!/bin/sh\nif [ "$1" = diff ]; then "{sfftrace}" "$@"; echo "died at exit" >&2; '
            f'exit 1; fi\nexec "{sfftrace}" "$@"\n')
os.chmod(wrapper, 0o755)
settings = os.path.join(installed, 'sfftrace-images', 'spheres_either_model.cmake')
rc, out = run(['cmake', f'-DSFFTRACE={wrapper}', f'-DSETTINGS={settings}', '-P',
               os.path.join(package_dir, 'sfftraceRunImageTest.cmake')])
r = result(installed, 'spheres_either_model')
if rc == 0 or r['verdict'] != 'error' or r['matched'] is not None or \
        'exited 1 after reporting exit 2' not in r['message'] or 'died at exit' not in r['message']:
    failures.append(f'a diff exiting otherwise than it reports was taken for a verdict: {r}\n{out}')
tree = os.path.join(tmp, 'suite-tree')
rc, out = configure(suite, tree, f'-Dsfftrace_DIR={os.path.abspath(a.build)}')
rc2, out2 = ctest(tree) if rc == 0 else (rc, out)
if rc2 != 0:
    failures.append(f'the example suite (build tree) does not pass:\n{out}{out2}')

# A wrong reference fails, with what a person and CDash need: the lamp's reference replaced by
# a picture of it with the other shading model.
wrong = os.path.join(suite, 'references', 'lamp.pic')
must([os.path.join(prefix, 'bin', 'sfftrace'), 'w128', 'h128', 'm0',
      os.path.join(suite, 'scenes', 'lamp.sff'), wrong])
rc, out = ctest(installed)
if rc == 0 or not re.search(r'\d+% tests passed, 1 tests failed out of 4', out) or \
        'lamp (Failed)' not in out:
    failures.append(f'a wrong reference did not fail exactly its test:\n{out}')
folder = os.path.join(installed, 'sfftrace-images', 'lamp')
r = result(installed, 'lamp')
if r['verdict'] != 'failure' or 'pixels' not in r['message']:
    failures.append(f'result.json of the failed test: {r}')
for cdash in ('TestImage', 'ValidImage', 'DifferenceImage2'):
    if not re.search(rf'<CTestMeasurementFile type="image/png" name="{cdash}">[^<]+\.png<', out):
        failures.append(f'the failed test prints no {cdash} line for CDash')
for f in ('rendered.pic', 'reference.pic', 'rendered.png', 'reference.png', 'difference.png',
          'result.json'):
    if not os.path.isfile(os.path.join(folder, f)):
        failures.append(f'the failed test left no {f}')
props = run(['ctest', '--test-dir', installed, '-R', '^lamp$', '--show-only=json-v1'])[1]
if 'ATTACHED_FILES_ON_FAIL' not in props or 'difference.png' not in props:
    failures.append('the test has no ATTACHED_FILES_ON_FAIL with its images')

# The report: the failed test first, its images inline, decoded by a real browser.
report = os.path.join(tmp, 'report.html')
out = must([os.path.join(prefix, 'bin', 'sfftrace'), 'report', installed, '-o', report])
html = open(report).read()
first = re.search(r'<section class="test (\w+)" id="([^"]+)"', html)
if not first or first.groups() != ('failure', 'lamp'):
    failures.append(f'the report does not begin with the failed test: {first and first.groups()}')
if html.count('src="data:image/png;base64,') < 3 or re.search(r'(src|href)="https?:', html):
    failures.append('the report does not hold the failed test\'s three images inline, or uses the network')
if '4 image test(s), 1 failed' not in out:
    failures.append(f'sfftrace report says: {out}')
if a.chromium:
    rc, dom = run([a.chromium, '--headless', '--no-sandbox', '--disable-gpu',
                   '--virtual-time-budget=10000', '--dump-dom', 'file://' + report], timeout=120)
    seen = re.search(r'data-images="(\d+)" data-decoded="(\d+)"', dom)
    if not seen or seen.group(1) != seen.group(2) or int(seen.group(1)) < 3:
        failures.append(f'Chromium did not decode every image of the report: '
                        f'{seen.groups() if seen else dom[-400:]}')
else:
    print('note: no chromium on PATH; the report was not opened in a browser')

# The update switch: the failing reference is rewritten from its render; nothing else changes.
before = {f: open(os.path.join(suite, 'references', f), 'rb').read()
          for f in os.listdir(os.path.join(suite, 'references'))}
# The test that wrote its reference fails, naming the file (plain ctest lists its name).
rc, out = ctest(installed, env={'SFFTRACE_TEST_UPDATE': '1'})
if rc == 0 or not re.search(r'\d+% tests passed, 1 tests failed out of 4', out) or \
        'lamp (Failed)' not in out or f'wrote {wrong}' not in out or \
        result(installed, 'lamp')['verdict'] != 'updated':
    failures.append(f'SFFTRACE_TEST_UPDATE=1 ctest did not rewrite the failing reference, '
                    f'failing its test and naming the file:\n{out}')
if open(wrong, 'rb').read() != original['lamp.pic']:
    failures.append('the rewritten reference is not the picture rendered')
for f, data in before.items():
    if f != 'lamp.pic' and open(os.path.join(suite, 'references', f), 'rb').read() != data:
        failures.append(f'SFFTRACE_TEST_UPDATE rewrote {f}, whose test passed')
rc, out = ctest(installed)
if rc != 0:
    failures.append(f'after the update the suite does not pass:\n{out}')

# A missing reference: the message says how to create it; the switch creates it.
missing = os.path.join(suite, 'references', 'spheres_jitter.png')
os.remove(missing)
rc, out = ctest(installed, '-R', '^spheres_jitter$')
message = result(installed, 'spheres_jitter')['message']
if rc == 0 or "SFFTRACE_TEST_UPDATE=1 ctest -R '^spheres_jitter$'" not in out or \
        'does not exist' not in message:
    failures.append(f'a missing reference does not fail with the way to create it:\n{out}')
rc, out = ctest(installed, '-R', '^spheres_jitter$', env={'SFFTRACE_TEST_UPDATE': '1'})
rendered = os.path.join(installed, 'sfftrace-images', 'spheres_jitter', 'rendered.png')
if rc == 0 or f'wrote {missing}' not in out or not os.path.isfile(missing) or open(missing, 'rb').read() != open(rendered, 'rb').read() \
        or result(installed, 'spheres_jitter')['verdict'] != 'created':
    failures.append(f'SFFTRACE_TEST_UPDATE=1 did not create the missing reference from the render:\n{out}')
rc, out = ctest(installed, '-R', '^spheres_jitter$')
if rc != 0:
    failures.append(f'the created reference does not pass its test:\n{out}')

# Failure cases, each a failed test with its message.
cases = os.path.join(tmp, 'cases')
os.makedirs(cases)
scene = os.path.join(suite, 'scenes', 'lamp.sff')
open(os.path.join(cases, 'text.png'), 'w').write('not a picture\n')
open(os.path.join(cases, 'broken.sff'), 'w').write(open(scene).read().replace('0.3 - Knob', 'x - Knob'))
must([os.path.join(prefix, 'bin', 'sfftrace'), '--size', '40x30', scene, '-o',
      os.path.join(cases, 'small.png')])
open(os.path.join(cases, 'CMakeLists.txt'), 'w').write(f'''
cmake_minimum_required(VERSION 3.20)
project(failure_cases NONE)
enable_testing()
find_package(sfftrace 0.1 REQUIRED)
sfftrace_add_image_test(NAME unreadable_reference SCENE {scene} REFERENCE text.png OPTIONS --size 40x30)
sfftrace_add_image_test(NAME different_size SCENE {scene} REFERENCE small.png OPTIONS --size 48x30)
sfftrace_add_image_test(NAME missing_scene SCENE no_such.sff REFERENCE small.png)
sfftrace_add_image_test(NAME render_failure SCENE broken.sff REFERENCE small.png OPTIONS --size 40x30)
''')
cases_build = os.path.join(tmp, 'cases-build')
rc, out = configure(cases, cases_build, f'-DCMAKE_PREFIX_PATH={prefix}')
if rc != 0:
    failures.append(f'the failure cases do not configure:\n{out}')
else:
    rc, out = ctest(cases_build)
    if '0% tests passed, 4 tests failed out of 4' not in out:
        failures.append(f'not every failure case failed:\n{out}')
    for name, want in (('unreadable_reference', 'text.png: cannot read: '),
                       ('different_size', 'sizes differ: reference 40 x 30, image 48 x 30'),
                       ('missing_scene', 'no_such.sff does not exist'),
                       ('render_failure',
                        "broken.sff:19: bad OBJECT (SPHERE) Radius: expected a number, found 'x'")):
        r = result(cases_build, name)
        if r['verdict'] not in ('failure', 'error') or want not in r['message'] or want not in out:
            failures.append(f'{name}: {r["verdict"]}: {r["message"]!r} (want {want!r})')

# The thresholds, the mask and the alternates through the function, on the lamp rendered with
# the other shading model (a few per cent of its pixels differ, some by more than 0.05).
options = os.path.join(tmp, 'options')
os.makedirs(options)
shutil.copy(scene, os.path.join(options, 'lamp.sff'))
for model, name in (('m0', 'other.png'), ('m0', 'other2.png')):
    must([sfftrace, model, '--size', '40x30', scene, '-o', os.path.join(options, name)])
for name, value in (('black.ppm', 0), ('white.ppm', 255)):
    with open(os.path.join(options, name), 'wb') as f:
        f.write(b'P6\n40 30\n255\n' + bytes([value]) * (40 * 30 * 3))
reference = os.path.join(options, 'lamp.png')
open(os.path.join(options, 'CMakeLists.txt'), 'w').write(f'''
cmake_minimum_required(VERSION 3.20)
project(options NONE)
enable_testing()
find_package(sfftrace 0.1 REQUIRED)
set(lamp SCENE lamp.sff OPTIONS --size 40x30)
sfftrace_add_image_test(NAME percent_allows ${{lamp}} REFERENCE other.png FAIL_PERCENT 100)
sfftrace_add_image_test(NAME hard_fail ${{lamp}} REFERENCE other.png FAIL_PERCENT 100 HARD_FAIL 0.05)
sfftrace_add_image_test(NAME warn_over ${{lamp}} REFERENCE other.png FAIL_PERCENT 100 WARN 0.9)
sfftrace_add_image_test(NAME warn_percent_allows ${{lamp}} REFERENCE other.png FAIL_PERCENT 100 WARN_PERCENT 100)
sfftrace_add_image_test(NAME masked_black ${{lamp}} REFERENCE other.png MASK black.ppm)
sfftrace_add_image_test(NAME masked_white ${{lamp}} REFERENCE other.png MASK white.ppm)
sfftrace_add_image_test(NAME none_matches ${{lamp}} REFERENCE other.png ALTERNATES other2.png)
sfftrace_add_image_test(NAME missing_mask ${{lamp}} REFERENCE other.png MASK no_such_mask.png)
''')
options_build = os.path.join(tmp, 'options-build')
rc, out = configure(options, options_build, f'-DCMAKE_PREFIX_PATH={prefix}')
if rc != 0:
    failures.append(f'the option cases do not configure:\n{out}')
else:
    ctest(options_build)
    for name, verdict, want in (
            # WARN defaults to FAIL, WARN_PERCENT to 0: failing pixels allowed still warn.
            ('percent_allows', 'warning', 'matches'),
            ('hard_fail', 'failure', 'differs'),
            ('warn_over', 'pass', 'matches'),
            ('warn_percent_allows', 'pass', 'matches'),
            ('masked_black', 'pass', 'matches'),
            ('masked_white', 'failure', 'differs'),
            ('none_matches', 'failure', f'closest: {os.path.join(options, "other")}'),
            ('missing_mask', 'error', f'the mask {os.path.join(options, "no_such_mask.png")} does not exist')):
        r = result(options_build, name)
        if r['verdict'] != verdict or want not in r['message']:
            failures.append(f'{name}: {r["verdict"]}: {r["message"]!r} (want {verdict}, {want!r})')
    # The update switch writes no reference where the mask, not the reference, is at fault.
    before = open(os.path.join(options, 'other.png'), 'rb').read()
    rc, out = ctest(options_build, '-R', '^missing_mask$', env={'SFFTRACE_TEST_UPDATE': '1'})
    if rc == 0 or result(options_build, 'missing_mask')['verdict'] != 'error' or \
            open(os.path.join(options, 'other.png'), 'rb').read() != before:
        failures.append(f'SFFTRACE_TEST_UPDATE=1 covered a missing mask:\n{out}')

# Mistakes in the CMake code stop the configuration, with the reason.
for call, want in (('sfftrace_add_image_test(NAME x SCENE a.sff)', 'REFERENCE is required'),
                   ('sfftrace_add_image_test(NAME x SCENE a.sff REFERENCE a.png FAIL abc)',
                    "FAIL 'abc' is not a number"),
                   ('sfftrace_add_image_test(NAME x/y SCENE a.sff REFERENCE a.png)', 'a NAME is made of'),
                   ('sfftrace_add_image_test(NAME x SCENE a.sff REFERENCE a.png COLOR red)',
                    'unknown arguments: COLOR')):
    bad = os.path.join(tmp, 'bad')
    shutil.rmtree(bad, ignore_errors=True)
    os.makedirs(bad)
    open(os.path.join(bad, 'CMakeLists.txt'), 'w').write(
        'cmake_minimum_required(VERSION 3.20)\nproject(bad NONE)\nenable_testing()\n'
        f'find_package(sfftrace REQUIRED)\n{call}\n')
    rc, out = configure(bad, os.path.join(bad, 'build'), f'-DCMAKE_PREFIX_PATH={prefix}')
    if rc == 0 or want not in out:
        failures.append(f'{call}: configured (exit {rc}) or without {want!r}:\n{out[-600:]}')
bad = os.path.join(tmp, 'version')
os.makedirs(bad)
open(os.path.join(bad, 'CMakeLists.txt'), 'w').write(
    'cmake_minimum_required(VERSION 3.20)\nproject(v NONE)\nfind_package(sfftrace 1.0 REQUIRED)\n')
rc, out = configure(bad, os.path.join(bad, 'build'), f'-DCMAKE_PREFIX_PATH={prefix}')
if rc == 0:
    failures.append('find_package(sfftrace 1.0) accepted version 0.x')

for f in failures:
    print('FAILED:', f)
print(f'package checks: {len(failures)} failure(s) (in {tmp})')
if not failures:
    shutil.rmtree(tmp, ignore_errors=True)
sys.exit(1 if failures else 0)
