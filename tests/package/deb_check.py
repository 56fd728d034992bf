#!/usr/bin/env python3
"""cpack -G DEB: the package holds the programs, the modules, the CMake package and the man page
under /usr; its dependencies (from dpkg-shlibdeps) name the runtime packages of Embree, TBB,
OpenImageIO and OpenSubdiv, each installed here in a version that satisfies it, and apt would
install it (simulated); installed by dpkg into a root of its own, outside the build tree (where
only its own modules load), its
sfftrace renders a scene to PNG (OpenImageIO's module) and to PIC, tessellates a patch
(OpenSubdiv's module), and compares the two pictures with sfftrace diff."""
import argparse, os, re, shutil, subprocess, sys, tempfile

ap = argparse.ArgumentParser()
ap.add_argument('--build', required=True)
ap.add_argument('--scene', required=True)
ap.add_argument('--patch-scene', required=True)
a = ap.parse_args()
tmp = tempfile.mkdtemp(prefix='deb-check-')
failures = []


def run(cmd, **kw):
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=600, **kw)
    if p.returncode != 0:
        sys.exit(f'FAILED: {" ".join(cmd)}: exit {p.returncode}\n{p.stdout}{p.stderr}')
    return p.stdout


run(['cpack', '-G', 'DEB', '-B', tmp, '--config', os.path.join(a.build, 'CPackConfig.cmake')])
debs = [f for f in os.listdir(tmp) if f.endswith('.deb')]
if len(debs) != 1:
    sys.exit(f'FAILED: cpack made {debs}')
deb = os.path.join(tmp, debs[0])
info = run(['dpkg-deb', '--field', deb, 'Package', 'Version', 'Architecture', 'Depends'])
depends = re.search(r'^Depends: (.*)$', info, re.M)
depends = depends.group(1) if depends else ''
for runtime in ('libembree3-3', 'libtbb12', 'libopenimageio2.4', 'libosdcpu3.5.0'):
    if not re.search(rf'(^|, ){re.escape(runtime)}( |,|$)', depends):
        failures.append(f'Depends does not name {runtime}: {depends}')
for dependency in filter(None, (d.strip() for d in depends.split(','))):
    m = re.match(r'^([^ (|]+)(?: \(([<>=]+) ([^)]+)\))?$', dependency.split('|')[0].strip())
    if not m:
        failures.append(f'cannot read the dependency {dependency!r}')
        continue
    name, relation, version = m.groups()
    have = subprocess.run(['dpkg-query', '-W', '-f=${Version}', name], capture_output=True, text=True)
    if have.returncode != 0 or not have.stdout:
        failures.append(f'{name} (a dependency) is not installed here')
    elif relation and subprocess.call(['dpkg', '--compare-versions', have.stdout,
                                       {'>=': 'ge', '<=': 'le', '=': 'eq', '>>': 'gt', '<<': 'lt'}[relation],
                                       version]) != 0:
        failures.append(f'{name} {have.stdout} does not satisfy {relation} {version}')

# apt, asked to install the package here without doing it, finds every dependency.
simulated = subprocess.run(['apt-get', 'install', '--simulate', '--no-install-recommends', deb],
                           capture_output=True, text=True, timeout=300)
if simulated.returncode != 0 or not re.search(r'^Inst sfftrace ', simulated.stdout, re.M):
    failures.append(f'apt-get install --simulate {deb}: exit {simulated.returncode}\n'
                    f'{simulated.stdout[-800:]}{simulated.stderr[-800:]}')

contents = run(['dpkg-deb', '--contents', deb])
for path in ('./usr/bin/sfftrace', './usr/bin/sfftrace-render', './usr/lib/sfftrace/libsfftrace_oiio.so',
             './usr/lib/sfftrace/libsfftrace_osd.so', './usr/lib/cmake/sfftrace/sfftraceConfig.cmake',
             './usr/lib/cmake/sfftrace/sfftraceImageTest.cmake', './usr/share/man/man1/sfftrace.1.gz'):
    if not re.search(rf' {re.escape(path)}$', contents, re.M):
        failures.append(f'the package lacks {path}')

# dpkg installs it into a root and package database of its own (the dependencies were checked
# against this system's above), and lists it as installed there.
root = os.path.join(tmp, 'root')
admin = os.path.join(root, 'var', 'lib', 'dpkg')
for folder in ('updates', 'info'):
    os.makedirs(os.path.join(admin, folder))
open(os.path.join(admin, 'status'), 'w').close()
run(['dpkg', f'--instdir={root}', f'--admindir={admin}', '--force-depends',
     '--force-script-chrootless', '--install', deb])
status = run(['dpkg-query', f'--admindir={admin}', '--show', '--showformat=${Status}', 'sfftrace'])
if status != 'install ok installed':
    failures.append(f'dpkg did not install the package: {status!r}')
sfftrace = os.path.join(root, 'usr', 'bin', 'sfftrace')
version = run([sfftrace, '--version'])
if version.split()[-1] not in debs[0]:
    failures.append(f'the package {debs[0]} holds {version.strip()}')
out = os.path.join(tmp, 'out')
os.makedirs(out)
run([sfftrace, '-q', '--size', '64x64', a.scene, '-o', os.path.join(out, 'a.png')])
run([sfftrace, '-q', '--size', '64x64', a.scene, '-o', os.path.join(out, 'a.pic')])
run([sfftrace, '-q', '--size', '64x64', '--patches', 'tessellate', a.patch_scene, '-o',
     os.path.join(out, 'patch.png')])
report = run([sfftrace, 'diff', os.path.join(out, 'a.pic'), os.path.join(out, 'a.png')])
if not report.rstrip().endswith('PASS'):
    failures.append(f'the packaged sfftrace diff: {report}')

for f in failures:
    print('FAILED:', f)
print(f'{debs[0]}: Depends: {depends}; {len(failures)} failure(s)')
if not failures:
    shutil.rmtree(tmp, ignore_errors=True)
sys.exit(1 if failures else 0)
