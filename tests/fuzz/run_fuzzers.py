#!/usr/bin/env python3
"""Runs the libFuzzer targets of tests/fuzz (built with -DSFFTRACE_BUILD_FUZZERS=ON) one after
another, each for --seconds, and fails (exit 1) when any of them finds a crash, a sanitizer
report, an exception other than a scene error, a timeout (a hang) or an input that takes more
than the memory limit.

Seeds: the repository's scenes of each language (scenes/, tests/bad, tests/nff, tests/scn) and,
when the shared folder is beside the checkout, its SPD and sample scenes. The corpus each run
grows is kept in --corpus (default BUILD/fuzz/corpus/LANGUAGE), so a later run goes on from it.
Artifacts (the inputs that failed) go to BUILD/fuzz/artifacts; reproduce one with
`BUILD/tests/fuzz/sfftrace_fuzz_sff ARTIFACT`.

  tests/fuzz/run_fuzzers.py --build build-fuzz --seconds 25          # what CI runs
  nice -n 19 tests/fuzz/run_fuzzers.py --build build-fuzz --seconds 1200 --only sff
"""
import argparse, glob, os, re, resource, shutil, subprocess, sys, time

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
SEEDS = {
    'sff': ['scenes/*.sff', 'tests/bad/*.sff', '../shared/scenes/*.sff', '../shared/scenes/*/*.sff',
            '../shared/spd/1/*.sff'],
    'nff': ['tests/nff/*.nff', '../shared/spd/1/*.nff'],
    'scn': ['tests/scn/*.scn', '../shared/scenes/*.scn', '../shared/scenes/*/*.scn'],
}
SEEDS['render'] = SEEDS['sff']  # SFF scenes, rendered
DICT = {'sff': 'sff', 'nff': 'nff', 'scn': 'scn', 'render': 'sff'}

ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
ap.add_argument('--build', required=True, help='the build folder configured with SFFTRACE_BUILD_FUZZERS=ON')
ap.add_argument('--seconds', type=int, required=True, help='fuzzing time per target')
ap.add_argument('--only', action='append', choices=sorted(SEEDS), help='run only these targets')
ap.add_argument('--corpus', help='folder holding one corpus folder per language')
ap.add_argument('--timeout', type=int, default=30,
                help='seconds one input may take before it counts as a hang')
ap.add_argument('--rss-limit-mb', type=int, default=2048)
ap.add_argument('--max-len', type=int, default=16384)
a = ap.parse_args()

build = os.path.abspath(a.build)
corpus_root = os.path.abspath(a.corpus or os.path.join(build, 'fuzz', 'corpus'))
artifacts = os.path.join(build, 'fuzz', 'artifacts')
os.makedirs(artifacts, exist_ok=True)
failed = []
for lang in a.only or sorted(SEEDS):
    binary = os.path.join(build, 'tests', 'fuzz', 'sfftrace_fuzz_' + lang)
    if not os.access(binary, os.X_OK):
        sys.exit(f'{binary} not found: configure {a.build} with -DSFFTRACE_BUILD_FUZZERS=ON '
                 '(clang++) and build the target sfftrace_fuzzers')
    seeds = os.path.join(build, 'fuzz', 'seeds', lang)
    shutil.rmtree(seeds, ignore_errors=True)
    os.makedirs(seeds)
    count = 0
    for pattern in SEEDS[lang]:
        for path in sorted(glob.glob(os.path.join(ROOT, pattern))):
            if os.path.getsize(path) <= a.max_len:
                shutil.copyfile(path, os.path.join(seeds, f'{count:04d}_' + os.path.basename(path)))
                count += 1
    corpus = os.path.join(corpus_root, lang)
    os.makedirs(corpus, exist_ok=True)
    cmd = [binary, f'-max_total_time={a.seconds}', f'-timeout={a.timeout}',
           f'-rss_limit_mb={a.rss_limit_mb}', f'-max_len={a.max_len}',
           '-dict=' + os.path.join(ROOT, 'tests', 'fuzz', DICT[lang] + '.dict'),
           '-artifact_prefix=' + os.path.join(artifacts, lang + '-'), '-print_final_stats=1',
           corpus, seeds]
    print(f'== {lang}: {count} seeds, corpus {corpus}', flush=True)
    start, used = time.time(), resource.getrusage(resource.RUSAGE_CHILDREN)
    p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                       errors='replace')
    wall = time.time() - start
    now = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = now.ru_utime + now.ru_stime - used.ru_utime - used.ru_stime
    log = p.stdout
    with open(os.path.join(build, 'fuzz', lang + '.log'), 'w') as f:
        f.write(log)
    runs = re.search(r'stat::number_of_executed_units:\s*(\d+)', log)
    rate = re.search(r'stat::average_exec_per_sec:\s*(\d+)', log)
    cov = re.findall(r'cov: (\d+) ft: (\d+) corp: (\d+)', log)
    summary = (f'{lang}: {runs.group(1) if runs else "?"} inputs in {wall:.0f} s '
               f'({cpu:.0f} CPU-s, {int(runs.group(1)) / max(cpu, 1e-9) if runs else 0:.0f} '
               f'per CPU-s), {rate.group(1) if rate else "?"} exec/s' +
               (f', coverage {cov[-1][0]} edges, {cov[-1][1]} features, corpus {cov[-1][2]}'
                if cov else ''))
    if p.returncode != 0:
        failed.append(lang)
        # The report: from libFuzzer's or the sanitizer's first line on.
        first = re.search(r'^(==\d+==|SUMMARY|.*(ERROR|deadly signal|timeout|out-of-memory)).*$',
                          log, re.M)
        print(log[first.start() if first else max(0, len(log) - 6000):][-12000:])
        print(f'{summary}: FAILED (exit {p.returncode}); the input is in {artifacts}')
    else:
        print(f'{summary}: no failure')
sys.exit(1 if failed else 0)
