#!/usr/bin/env python3
"""Runs the shared refcheck.py over manifest rows, or exits 77 (CTest: skipped) with a clear
message when the shared folder with the reference pictures is not there, or a program the
scenes need (--needs cpp) is not installed. sfftrace runs with --check-finite (through a
wrapper, since refcheck.py passes only the manifest's rtrace words), so a NaN or infinite pixel
fails the picture."""
import argparse, os, shlex, shutil, subprocess, sys, tempfile

ap = argparse.ArgumentParser()
ap.add_argument('--shared', required=True)
ap.add_argument('--bin', required=True)
ap.add_argument('--manifest', required=True, help='relative to --shared')
ap.add_argument('--only', required=True)
ap.add_argument('--skip', default='^$')
ap.add_argument('--scene-ext', help='render the scene with this extension instead (e.g. .nff)')
ap.add_argument('--scene-column', help='manifest column naming the scene to render (e.g. scn)')
ap.add_argument('--needs', action='append', default=[],
                help='a program the scenes need on PATH (e.g. cpp); skipped without it')
a = ap.parse_args()
for program in a.needs:
    if shutil.which(program) is None:
        print(f'SKIPPED: these scenes need {program}, which is not installed (not on PATH)')
        sys.exit(77)
tool = os.path.join(a.shared, 'tools', 'refcheck.py')
manifest = os.path.join(a.shared, a.manifest)
if not (os.path.isfile(tool) and os.path.isfile(manifest)):
    print(f'SKIPPED: reference pictures not found ({manifest}); put the shared folder beside the checkout')
    sys.exit(77)
wrapper = os.path.join(tempfile.mkdtemp(prefix='refcheck-bin-'), 'sfftrace')
with open(wrapper, 'w') as f:
    f.write(f'#!/bin/sh\nexec {shlex.quote(os.path.abspath(a.bin))} --check-finite "$@"\n')
os.chmod(wrapper, 0o755)
sys.exit(subprocess.call([sys.executable, tool, '--bin', wrapper, '--manifest', manifest,
                          '--only', a.only, '--skip', a.skip] +
                         (['--scene-ext', a.scene_ext] if a.scene_ext else []) +
                         (['--scene-column', a.scene_column] if a.scene_column else [])))
