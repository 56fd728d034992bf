#!/usr/bin/env python3
"""The man page docs/sfftrace.1 against --help: the options of each section (OPTIONS, DIFF,
REPORT, MERGE, FARM) are exactly those of `sfftrace --help` and `sfftrace diff|report|merge|farm --help`
list, the version in its title is the program's, and groff formats it without a warning."""
import argparse, re, subprocess, sys

ap = argparse.ArgumentParser()
ap.add_argument('--bin', required=True)
ap.add_argument('--man', required=True)
a = ap.parse_args()
failures = []


def help_options(*words):
    text = subprocess.run([a.bin, *words, '--help'], capture_output=True, text=True).stdout
    options = set()
    for line in text.splitlines():
        column = re.match(r'^  (-\S.*?)(?:\s{2,}|$)', line)  # the option column of a line
        if column:
            options |= set(re.findall(r'(?<![\w-])(--?[a-z][a-z0-9-]*)', column.group(1)))
    return options


page = open(a.man).read()
sections = {}
for chunk in re.split(r'^\.SH ', page, flags=re.M)[1:]:
    title, _, body = chunk.partition('\n')
    tags = re.findall(r'^\.TP\n(.*)$', body, flags=re.M)
    options = set()
    for tag in tags:
        tag = tag.replace('\\-', '-')
        options |= set(re.findall(r'\\fB(--?[a-z][a-z0-9-]*)\\fR', tag))
    sections[title.strip().strip('"')] = options

for section, words in (('OPTIONS', []), ('DIFF', ['diff']), ('REPORT', ['report']),
                       ('MERGE', ['merge']), ('FARM', ['farm'])):
    want, have = help_options(*words), sections.get(section, set())
    if not want:
        failures.append(f'sfftrace {" ".join(words)} --help lists no options')
    if want - have:
        failures.append(f'section {section} lacks {sorted(want - have)}')
    if have - want:
        failures.append(f'section {section} has {sorted(have - want)}, which --help does not list')

version = subprocess.run([a.bin, '--version'], capture_output=True, text=True).stdout.split()[-1]
title = re.search(r'^\.TH .*"sfftrace ([^"]+)"', page, flags=re.M)
if not title or title.group(1) != version:
    failures.append(f'the title names {title.group(1) if title else "no version"}, sfftrace is {version}')
groff = subprocess.run(['groff', '-man', '-Tutf8', '-ww', '-z', a.man], capture_output=True, text=True)
if groff.returncode != 0 or groff.stderr.strip():
    failures.append(f'groff: {groff.stderr.strip()}')

for f in failures:
    print('FAILED:', f)
print(f'{sum(map(len, sections.values()))} options in the man page; {len(failures)} failure(s)')
sys.exit(1 if failures else 0)
