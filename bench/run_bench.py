#!/usr/bin/env python3
"""Time sfftrace against the reference rtrace and POV-Ray, scene by scene, in one run.

    bench/run_bench.py --rtrace /work/ref/bin/rtrace --povray /usr/bin/povray \
        --raw-rays build/bench/raw_rays --max-other-load 0.3

For every scene and size it runs, interleaved and --repeat times: sfftrace with one thread
and with --threads threads, rtrace (when --rtrace is given) and POV-Ray with one and with
--threads threads (when --povray is given and the scene has a .pov beside it).  Each run's
wall time is taken with time.perf_counter around the child process, its CPU time from the
child's own rusage (os.wait4), its peak memory from its VmHWM sampled while it runs (the
rusage peak includes this script's own memory, see wait_sampling_peak), or for sfftrace the
VmHWM it reports itself (sampling would take a core from it, see run_timed).  sfftrace's --stats,
rtrace's statistics and POV-Ray's render statistics give the rays by kind and the time per
phase.  The reported value of every quantity is the median over the repeats.  sfftrace's
picture is compared with rtrace's with OpenImageIO's idiff.  With --raw-rays, bench/raw_rays
gives each scene's kernel rates: the renderer's queries and pure Embree's on the scene's own
eye and shadow rays; the render's Mrays/s is set against the fastest pure-Embree rate.

The Markdown tables go to standard output (and --markdown), everything measured to --json.
"""

import argparse
import datetime
import json
import math
import os
import re
import select
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
DEFAULT_SCENES = sorted((REPO.parent / "shared" / "spd" / "default").glob("*.sff"))
# A pixel counts as different when a channel is off by more than 2 of 255 levels.
DIFF_THRESHOLD = 2.5 / 255.0
# The reference's default limits on objects, lights, surfaces and CSG levels.
RTRACE_LIMITS = {"O": 25000, "L": 16, "S": 256, "C": 256}


def busy_cpu_seconds():
    """CPU seconds the whole machine has spent busy since boot (/proc/stat)."""
    fields = [int(v) for v in Path("/proc/stat").read_text().split("\n", 1)[0].split()[1:]]
    user, nice, system, _idle, _iowait, irq, softirq, steal = fields[:8]
    return (user + nice + system + irq + softirq + steal) / os.sysconf("SC_CLK_TCK")


def add_max_other_load_argument(parser):
    """The --max-other-load option of every bench script, which wait_for_quiet serves."""
    parser.add_argument("--max-other-load", type=float, metavar="CORES",
                        help="before each run, wait (up to 5 min) until other work keeps "
                             "fewer than CORES cores busy")


def wait_for_quiet(max_other_cores, timeout_s=300.0):
    """Waits until other work keeps less than max_other_cores busy over a second."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        before = busy_cpu_seconds()
        time.sleep(1.0)
        if busy_cpu_seconds() - before < max_other_cores:
            return


def vm_hwm_kib(pid):
    """The peak resident set of a running process's own memory (VmHWM), or 0."""
    try:
        with open(f"/proc/{pid}/status", "rb") as f:
            match = re.search(rb"^VmHWM:\s+(\d+)", f.read(), re.MULTILINE)
    except OSError:
        return 0
    return int(match.group(1)) if match else 0


def wait_sampling_peak(pid):
    """Waits for the child; returns its wait status, rusage and VmHWM peak in KiB.

    The child's ru_maxrss cannot be trusted for small peaks: Linux carries the forking
    parent's resident set into it (fork copies it, exec records the old memory's peak), so
    every child seems to use at least as much as this Python process (tens of MiB with
    matplotlib loaded).  VmHWM counts only the memory of the running program, so it is sampled
    until the child exits, every 1 ms at first and every 20 ms later; a pidfd wakes this loop
    the moment the child exits, so the wall time stays exact.
    """
    pidfd = os.pidfd_open(pid) if hasattr(os, "pidfd_open") else None
    peak, interval = 0, 0.001
    try:
        while True:
            done, status, usage = os.wait4(pid, os.WNOHANG)
            if done:
                return status, usage, peak
            peak = max(peak, vm_hwm_kib(pid))
            if pidfd is not None:
                select.select([pidfd], [], [], interval)
            else:
                time.sleep(interval)
            interval = min(0.02, interval * 1.5)
    finally:
        if pidfd is not None:
            os.close(pidfd)


def sfftrace_peak_mib(log):
    """The peak sfftrace --stats reports: its own VmHWM, read after the image is written."""
    return number(r"^peak memory\s+([\d.]+) MiB", log)


def run_timed(command, cwd, log_path, own_peak=None):
    """Runs command with stdout and stderr into log_path; returns its measurements.

    `other_cores` is how many cores other work on the machine kept busy meanwhile, on
    average: the machine's busy time less the child's CPU time, over the wall time.
    `peak_mib` is the peak own_peak(log) finds in the child's output when given: the child is
    then not sampled, since on a machine whose every core the child keeps busy the sampling
    takes a core from it (sfftrace's 1024² jacks with 2 threads: 27.3 ms unsampled, 31.9 ms
    sampled, median of 30). Otherwise it is the child's sampled VmHWM (see
    wait_sampling_peak), or its ru_maxrss when it ended before the first sample.
    `maxrss_mib` is ru_maxrss as the kernel reports it.
    """
    with open(log_path, "wb") as log:
        busy = busy_cpu_seconds()
        start = time.perf_counter()
        child = subprocess.Popen(command, cwd=cwd, stdout=log, stderr=subprocess.STDOUT)
        if own_peak:
            _, status, usage = os.wait4(child.pid, 0)
            hwm_kib = 0
        else:
            status, usage, hwm_kib = wait_sampling_peak(child.pid)
        wall = time.perf_counter() - start
        busy = busy_cpu_seconds() - busy
    # os.wait4 reaped the child; tell the Popen object so.
    child.returncode = os.waitstatus_to_exitcode(status)
    cpu = usage.ru_utime + usage.ru_stime
    text = Path(log_path).read_text(errors="replace")
    reported = own_peak(text) if own_peak else None
    return {
        "rc": child.returncode,
        "wall_s": wall,
        "user_s": usage.ru_utime,
        "sys_s": usage.ru_stime,
        "peak_mib": reported if reported is not None else (hwm_kib or usage.ru_maxrss) / 1024.0,
        "maxrss_mib": usage.ru_maxrss / 1024.0,
        "other_cores": max(0.0, busy - cpu) / wall,
        "log": text,
    }


def number(pattern, text, default=None):
    match = re.search(pattern, text, re.MULTILINE)
    return float(match.group(1)) if match else default


def parse_sfftrace(log):
    rays = {kind: number(rf"^{kind} rays\s+(\d+)", log)
            for kind in ("eye", "shadow", "reflected", "refracted")}
    return {
        "rays": rays,
        "mrays_s": number(r"^total rays\s+\d+ \(([\d.]+) Mrays/s\)", log),
        "read_s": number(r"^time read\s+([\d.]+)", log),
        "build_s": number(r"^time build\s+([\d.]+)", log),
        "render_s": number(r"^time render\s+([\d.]+)", log),
        "write_s": number(r"^time write\s+([\d.]+)", log),
    }


def parse_rtrace(log):
    """rtrace's statistics; its times are CPU seconds, in steps of 0.01 s."""
    rays = {kind: number(rf"^Total {kind} rays:\s+(\d+)", log, 0.0)
            for kind in ("eye", "shadow", "reflected", "refracted")}
    render = number(r"tracing - ([\d.]+) second", log)
    return {
        "rays": rays,
        "mrays_s": sum(rays.values()) / render / 1e6 if render else None,
        "read_s": number(r"reading - ([\d.]+) second", log),
        "build_s": number(r"enclosing - ([\d.]+) second", log),
        "render_s": render,
    }


def parse_povray(log):
    """POV-Ray's statistics: 'Rays' are eye, reflected and refracted rays together."""
    def seconds(phase):
        return number(rf"{phase} Time:.*\(([\d.]+) seconds\)", log)

    rays = {
        "eye": number(r"^Pixels:\s+(\d+)", log),
        "shadow": number(r"^Shadow Ray Tests:\s+(\d+)", log, 0.0),
        "reflected": number(r"^Reflected Rays:\s+(\d+)", log, 0.0),
        "refracted": number(r"^Refracted Rays:\s+(\d+)", log, 0.0),
    }
    render = seconds("Trace")
    total = number(r"^Rays:\s+(\d+)", log, 0.0) + rays["shadow"]
    return {
        "rays": rays,
        "mrays_s": total / render / 1e6 if render else None,
        "read_s": seconds("Parse"),
        "build_s": seconds("Bounding"),
        "render_s": render,
    }


def rtrace_limit_words(scene):
    """The +O/+S/+L/+C words rtrace needs for this scene.

    A title line holding such words (as scn2sff and gen_scene.py write) is taken as it is;
    otherwise the surfaces are counted and +S is raised to the next power of ten when the
    reference's 256 is too few.
    """
    with open(scene, encoding="latin-1") as f:
        title = f.readline()
        hints = re.findall(r"\+([OLSC])(\d+)", title)
        if hints:
            return [f"+{key}{value}" for key, value in hints
                    if int(value) > RTRACE_LIMITS[key]]
        lines = [line.rstrip("\n") for line in f]
    # View (4 lines), Colors header and 2 lines, Lights header, lights up to an empty line,
    # the Surfaces header, then the surfaces up to an empty line.
    position = 8
    while position < len(lines) and lines[position]:
        position += 1
    surfaces = 0
    for line in lines[position + 2:]:
        if not line:
            break
        surfaces += not line.startswith("#")
    if surfaces <= RTRACE_LIMITS["S"]:
        return []
    return [f"+S{10 ** math.ceil(math.log10(surfaces))}"]


def renderers(args, scene, size, out_dir, stem):
    """(name, command, cwd, output image or None, parser) for every renderer to run."""
    cwd = scene.parent
    out = out_dir / stem
    jobs = []
    thread_counts = dict.fromkeys((1, args.threads))
    for threads in thread_counts:
        jobs.append((f"sfftrace-{threads}t",
                     [args.sfftrace, "--stats", "-q", "--threads", str(threads),
                      "--size", f"{size}x{size}", str(scene), f"{out}_sfftrace{threads}.pic"],
                     cwd, Path(f"{out}_sfftrace{threads}.pic"), parse_sfftrace))
    if args.rtrace:
        jobs.append(("rtrace",
                     [args.rtrace, f"w{size}", f"h{size}", *rtrace_limit_words(scene),
                      str(scene), f"{out}_rtrace.pic"],
                     cwd, Path(f"{out}_rtrace.pic"), parse_rtrace))
    pov = scene.with_suffix(".pov")
    if args.povray and pov.exists():
        for threads in thread_counts:
            jobs.append((f"povray-{threads}t",
                         [args.povray, f"+I{pov.name}", f"+O{out}_povray{threads}.png",
                          f"+W{size}", f"+H{size}", "-D", "+FN", "-A", f"+WT{threads}"],
                         cwd, None, parse_povray))
    return jobs


# bench/raw_rays' benchmarks by name (BM_<name>/threads:<n>), as the kinds of kernel_mrays_s;
# a trailing _Sse (the pure scene's spheres and cones tested four lanes at a time) adds "+sse".
KERNEL_KINDS = {
    "EyeRays": "eye",  # the renderer's Intersect, one ray at a time
    "EyeAndShadowRays": "eye+shadow",  # the renderer's Intersect and Occluded
    "RendererEyeCoherent": "renderer-eye-coherent",  # IntersectCoherent, a render's batches
    "RendererShadowRays": "renderer-shadow",  # Occluded
    "RendererShadowCoherent": "renderer-shadow-coherent",  # OccludedCoherent, per batch
    "Pure1": "pure-1",  # rtcIntersect1
    "Pure1M": "pure-1M",  # rtcIntersect1M over rows, coherent
    "Pure16": "pure-16",  # rtcIntersect16 over 4x4 tiles, coherent
    "PureNM": "pure-NM",  # rtcIntersectNM, N = 16, coherent
    "PureOccluded1": "pure-occluded-1",  # rtcOccluded1 on the shadow rays
    "PureOccluded1M": "pure-occluded-1M",  # rtcOccluded1M per block of 4 rows, coherent
}
# The columns of the per-query table: (label, kind); a kind's +sse rate goes beside it.
KERNEL_COLUMNS = [("renderer Intersect", "eye"), ("renderer coherent", "renderer-eye-coherent"),
                  ("renderer Occluded", "renderer-shadow"),
                  ("renderer Occluded coherent", "renderer-shadow-coherent"),
                  ("pure 1", "pure-1"), ("pure 1M", "pure-1M"), ("pure 16", "pure-16"),
                  ("pure NM", "pure-NM"), ("pure occluded 1", "pure-occluded-1"),
                  ("pure occluded 1M", "pure-occluded-1M")]


def kernel_kind(name):
    """The kind of one raw_rays benchmark name (BM_<name>), its own name when not known."""
    base, sse = (name[:-4], True) if name.endswith("_Sse") else (name, False)
    return KERNEL_KINDS.get(base, base) + ("+sse" if sse else "")


def kernel_rates(raw_rays, scene, size, repeat=1):
    """Mrays/s of bench/raw_rays on this scene: {"eye-1t": ..., "pure-NM-2t": ...}, and the
    checks it reports on stderr (pure Embree against itself and against the renderer).

    With repeat > 1 every benchmark runs that many times, the repetitions of all of them
    interleaved in random order, and the median is taken."""
    env = dict(os.environ, SFFTRACE_BENCH_SCENE=str(scene), SFFTRACE_BENCH_SIZE=str(size))
    command = [raw_rays, "--benchmark_format=json"]
    if repeat > 1:
        command += [f"--benchmark_repetitions={repeat}",
                    "--benchmark_enable_random_interleaving=true"]
    result = subprocess.run(command, env=env, capture_output=True, text=True, check=True)
    samples = {}
    for bench in json.loads(result.stdout)["benchmarks"]:
        if bench.get("run_type", "iteration") != "iteration" or "rays" not in bench:
            continue
        match = re.match(r"BM_(\w+)/threads:(\d+)", bench["name"])
        key = f"{kernel_kind(match.group(1))}-{match.group(2)}t"
        samples.setdefault(key, []).append(bench["rays"] / 1e6)
    rates = {key: statistics.median(values) for key, values in samples.items()}
    checks = [line for line in result.stderr.splitlines()
              if line.startswith(("pure Embree scene", "rays:", "check ", "agreement "))]
    return rates, checks


def fastest_of(kernel, threads, kinds):
    """The fastest rate among these kinds (each with its +sse variant) at this thread count, and
    its kind, or (None, None)."""
    rates = [(kernel[f"{kind}{sse}-{threads}t"], kind + sse) for kind in kinds
             for sse in ("", "+sse") if f"{kind}{sse}-{threads}t" in kernel]
    return max(rates) if rates else (None, None)


def fastest_pure(kernel, threads):
    """The fastest pure-Embree rate at this thread count and its kind, or (None, None)."""
    return fastest_of(kernel, threads, [kind for kind in KERNEL_KINDS.values()
                                        if kind.startswith("pure-")])


# Pure Embree's coherent queries, by ray kind: what the renderer's queries are measured against.
PURE_COHERENT_EYE = ["pure-1M", "pure-16", "pure-NM"]
PURE_COHERENT_SHADOW = ["pure-occluded-1M"]


def pic_to_ppm(pic, ppm):
    """rtrace's PIC (uint16 LE width and height, then RGB bytes, top row first) as P6."""
    data = pic.read_bytes()
    width = int.from_bytes(data[0:2], "little")
    height = int.from_bytes(data[2:4], "little")
    ppm.write_bytes(b"P6\n%d %d\n255\n" % (width, height) + data[4:])


def image_error(test_pic, ref_pic):
    """RMSE and max error in 8-bit levels and the share of pixels over 2 levels, by idiff."""
    test_ppm, ref_ppm = test_pic.with_suffix(".ppm"), ref_pic.with_suffix(".ppm")
    pic_to_ppm(test_pic, test_ppm)
    pic_to_ppm(ref_pic, ref_ppm)
    report = subprocess.run(
        ["idiff", "-v", "-a", "-warn", f"{DIFF_THRESHOLD:.6f}", "-fail", "1",
         str(test_ppm), str(ref_ppm)],
        capture_output=True, text=True, check=False).stdout
    return {
        "rmse_levels": number(r"RMS error = ([\d.eE+-]+)", report, 0.0) * 255.0,
        "max_levels": number(r"Max error\s+= ([\d.eE+-]+)", report, 0.0) * 255.0,
        # The first "over" line is the -warn threshold's.
        "over_2_levels_pct": number(r"pixels \(([\d.eE+-]+)%\) over", report, 0.0),
    }


def median_run(runs):
    """The median of every measured quantity over the repeats of one renderer."""
    ok = [r for r in runs if r["rc"] == 0]
    if not ok:
        return {"failed": True, "rc": runs[0]["rc"], "log_tail": runs[0]["log"][-400:]}

    def med(values):
        values = [v for v in values if v is not None]
        return statistics.median(values) if values else None

    stats = [r["stats"] for r in ok]
    summary = {key: med([r[key] for r in ok])
               for key in ("wall_s", "user_s", "sys_s", "peak_mib", "other_cores")}
    summary["walls_s"] = [r["wall_s"] for r in ok]
    summary["cpu_pct"] = 100.0 * (summary["user_s"] + summary["sys_s"]) / summary["wall_s"]
    for key in ("mrays_s", "read_s", "build_s", "render_s"):
        summary[key] = med([s.get(key) for s in stats])
    summary["rays"] = stats[0]["rays"]
    return summary


def geometric_mean(values):
    values = [v for v in values if v]
    return math.exp(sum(map(math.log, values)) / len(values)) if values else None


def renderer_file(sfftrace):
    """The file that holds the renderer: the sfftrace command is a launcher that starts the
    sfftrace-render beside it, whose build is the one that matters (times, cache keys)."""
    beside = Path(sfftrace).with_name("sfftrace-render")
    return str(beside) if Path(sfftrace).name == "sfftrace" and beside.is_file() else sfftrace


def machine_info(sfftrace):
    cpu = re.search(r"^model name\s*:\s*(.*)$", Path("/proc/cpuinfo").read_text(), re.M)
    mem = number(r"^MemTotal:\s+(\d+)", Path("/proc/meminfo").read_text())
    git = subprocess.run(["git", "-C", str(REPO), "describe", "--always", "--dirty"],
                         capture_output=True, text=True, check=False).stdout.strip()
    version = subprocess.run([sfftrace, "--version"], capture_output=True, text=True,
                             check=False).stdout.strip()
    built = datetime.datetime.fromtimestamp(os.path.getmtime(renderer_file(sfftrace)))
    return {"cpu": cpu.group(1) if cpu else "?", "cpus": os.cpu_count(),
            "memory_gib": round(mem / 2**20, 1) if mem else None, "harness_git": git,
            "sfftrace": sfftrace, "sfftrace_version": version,
            "sfftrace_built": built.isoformat(timespec="seconds"),
            "date": datetime.datetime.now().isoformat(timespec="seconds")}


def bench_scene(args, scene, size, out_dir):
    label = f"{scene.parent.name}/{scene.stem}"
    stem = f"{scene.parent.name}_{scene.stem}_{size}"
    jobs = renderers(args, scene, size, out_dir, stem)
    load_before = os.getloadavg()[0]
    runs = {name: [] for name, *_ in jobs}
    for repeat in range(args.repeat):
        for name, command, cwd, _, parser in jobs:
            if args.max_other_load is not None:
                wait_for_quiet(args.max_other_load)
            own_peak = sfftrace_peak_mib if parser is parse_sfftrace else None
            result = run_timed(command, cwd, out_dir / f"{stem}_{name}_{repeat}.log", own_peak)
            result["stats"] = parser(result["log"]) if result["rc"] == 0 else {}
            runs[name].append(result)
            if result["rc"] != 0:
                print(f"warning: {label} {name} exited with {result['rc']}", file=sys.stderr)
    entry = {"scene": label, "size": size, "load_before": load_before,
             "load_after": os.getloadavg()[0],
             "commands": {name: [str(c) for c in command] for name, command, *_ in jobs},
             "results": {name: median_run(r) for name, r in runs.items()}}
    images = {name: image for name, _, _, image, _ in jobs if image}
    results = entry["results"]
    many = f"sfftrace-{args.threads}t"
    if "rtrace" in images and not results["rtrace"].get("failed") \
            and not results[many].get("failed"):
        entry["error_vs_rtrace"] = image_error(images[many], images["rtrace"])
    if args.raw_rays:
        if args.max_other_load is not None:
            wait_for_quiet(args.max_other_load)
        entry["kernel_mrays_s"], entry["kernel_checks"] = kernel_rates(
            args.raw_rays, scene, size, args.kernel_repeat)
    if not results["sfftrace-1t"].get("failed") and not results[many].get("failed"):
        entry["threads_identical"] = \
            images["sfftrace-1t"].read_bytes() == images[many].read_bytes()
    return entry


def fmt(value, digits=2):
    return "–" if value is None else f"{value:.{digits}f}"


def rays_text(rays):
    return " / ".join(f"{rays[k] / 1e6:.2f}" if rays.get(k) is not None else "?"
                      for k in ("eye", "shadow", "reflected", "refracted"))


def ratio(numerator, denominator):
    if numerator is None or not denominator:
        return None
    return numerator / denominator


def speedups_vs_rtrace(report):
    """Geometric means over the scenes of rtrace's wall time over sfftrace's."""
    names = dict.fromkeys(("sfftrace-1t", f"sfftrace-{report['threads']}t"))
    walls = {n: [] for n in names}
    for e in report["scenes"]:
        r = e["results"]
        for n in names:
            walls[n].append(ratio(r.get("rtrace", {}).get("wall_s"), r[n].get("wall_s")))
    return {n: geometric_mean(v) for n, v in walls.items()}


def renderer_names(report):
    threads = report["threads"]
    names = dict.fromkeys(("sfftrace-1t", f"sfftrace-{threads}t", "rtrace", "povray-1t",
                           f"povray-{threads}t"))
    return [n for n in names if any(n in e["results"] for e in report["scenes"])]


def wall_table(report):
    """Wall times side by side, the speed-ups and how busy other work kept the machine."""
    present = renderer_names(report)
    many = f"sfftrace-{report['threads']}t"
    lines = ["## Wall time (s, median)", "",
             "| scene | size | " + " | ".join(present) + " | rtrace / sfftrace-1t | "
             f"rtrace / {many} | 1t / {report['threads']}t | other load |",
             "|---|---" + "|---" * len(present) + "|---|---|---|---|"]
    for e in report["scenes"]:
        r = e["results"]
        wall = {n: r[n].get("wall_s") if n in r else None for n in present}
        others = max(s.get("other_cores", 0.0) for s in r.values())
        lines.append(f"| {e['scene']} | {e['size']} | "
                     + " | ".join(fmt(wall[n]) for n in present)
                     + f" | {fmt(ratio(wall.get('rtrace'), wall['sfftrace-1t']))}"
                     f" | {fmt(ratio(wall.get('rtrace'), wall[many]))}"
                     f" | {fmt(ratio(wall['sfftrace-1t'], wall[many]))} | {others:.2f} |")
    g = report["geomean_speedup_vs_rtrace"]
    if g.get(many):
        lines += ["", f"Geometric mean of rtrace / sfftrace wall time: {fmt(g['sfftrace-1t'])} "
                  f"(1 thread), {fmt(g[many])} ({report['threads']} threads).",
                  "", "Other load: the most cores other work kept busy during one renderer's "
                  "runs (median over the repeats)."]
    return lines


def renderer_table(report):
    lines = ["", "## Per renderer (medians; rays in millions: eye / shadow / reflected / "
             "refracted; rtrace counts object tests on shadow paths as shadow rays, POV-Ray "
             "counts pixels as eye rays; rtrace's times are CPU seconds)", "",
             "| scene | size | renderer | wall s | render s | read+build s | rays | Mrays/s "
             "| peak MiB | CPU % | other load |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for e in report["scenes"]:
        for name in renderer_names(report):
            s = e["results"].get(name)
            if s is None:
                continue
            head = f"| {e['scene']} | {e['size']} | {name} |"
            if s.get("failed"):
                lines.append(f"{head} failed (rc {s['rc']}) | | | | | | | |")
                continue
            setup = None if s["read_s"] is None else s["read_s"] + (s["build_s"] or 0.0)
            lines.append(f"{head} {fmt(s['wall_s'])} | {fmt(s['render_s'])} | "
                         f"{fmt(setup, 3)} | {rays_text(s['rays'])} | {fmt(s['mrays_s'])} | "
                         f"{fmt(s['peak_mib'], 1)} | {fmt(s['cpu_pct'], 0)} | "
                         f"{s['other_cores']:.2f} |")
    return lines


def error_table(report):
    threads = report["threads"]
    lines = ["", f"## Image error of sfftrace-{threads}t against rtrace (8-bit levels)", "",
             f"| scene | size | RMSE | max | pixels > 2 levels | 1t == {threads}t |",
             "|---|---|---|---|---|---|"]
    for e in report["scenes"]:
        err = e.get("error_vs_rtrace")
        if err:
            same = {True: "yes", False: "**no**"}.get(e.get("threads_identical"), "–")
            lines.append(f"| {e['scene']} | {e['size']} | {err['rmse_levels']:.2f} | "
                         f"{err['max_levels']:.0f} | {err['over_2_levels_pct']:.3f} % | "
                         f"{same} |")
    return lines


def kernel_table(report):
    """The render's Mrays/s against bench/raw_rays' eye + shadow ray rate through the
    renderer's queries, and against the fastest pure-Embree rate, per thread count."""
    counts = list(dict.fromkeys((1, report["threads"])))
    lines = ["", "## Kernel limit: bench/raw_rays (eye rays, and eye rays plus one shadow ray "
             "per hit, through the renderer's queries; the fastest pure-Embree query on the "
             "same rays) against the render's Mrays/s", "",
             "| scene | size | " + " | ".join(
                 f"eye {t}t | eye+shadow {t}t | render {t}t | render / kernel {t}t | "
                 f"fastest pure {t}t | render / pure {t}t"
                 for t in counts) + " |",
             "|---|---" + "|---|---|---|---|---|---" * len(counts) + "|"]
    for e in report["scenes"]:
        kernel = e.get("kernel_mrays_s")
        if not kernel:
            continue
        cells = []
        for t in counts:
            render = e["results"][f"sfftrace-{t}t"].get("mrays_s")
            limit = kernel.get(f"eye+shadow-{t}t")
            pure, kind = fastest_pure(kernel, t)
            cells += [fmt(kernel.get(f"eye-{t}t")), fmt(limit), fmt(render),
                      fmt(ratio(render, limit)),
                      f"{fmt(pure)} ({kind})" if pure else "–", fmt(ratio(render, pure))]
        lines.append(f"| {e['scene']} | {e['size']} | " + " | ".join(cells) + " |")
    return lines


def kernel_query_table(report):
    """bench/raw_rays' rate of every kind of query (Mrays/s), per scene and thread count; a
    pure query's rate with the SSE sphere and cone tests follows it in brackets."""
    counts = list(dict.fromkeys((1, report["threads"])))
    lines = ["", "## Kernel rates by query (bench/raw_rays, Mrays/s; eye rays, and the shadow "
             "rays of their hits towards the first light; [SSE spheres and cones])", "",
             "| scene | size | threads | " + " | ".join(label for label, _ in KERNEL_COLUMNS)
             + " | fastest pure | render | render / fastest pure |",
             "|---|---|---" + "|---" * len(KERNEL_COLUMNS) + "|---|---|---|"]
    for e in report["scenes"]:
        kernel = e.get("kernel_mrays_s")
        if not kernel:
            continue
        for t in counts:
            cells = []
            for _, kind in KERNEL_COLUMNS:
                cell = fmt(kernel.get(f"{kind}-{t}t"), 1)
                if f"{kind}+sse-{t}t" in kernel:
                    cell += f" [{fmt(kernel[f'{kind}+sse-{t}t'], 1)}]"
                cells.append(cell)
            render = e["results"][f"sfftrace-{t}t"].get("mrays_s")
            pure, kind = fastest_pure(kernel, t)
            cells += [f"{fmt(pure, 1)} ({kind})" if pure else "–", fmt(render, 1),
                      fmt(ratio(render, pure))]
            lines.append(f"| {e['scene']} | {e['size']} | {t} | " + " | ".join(cells) + " |")
    return lines


def query_share_table(report):
    """The renderer's eye and shadow queries against pure Embree's fastest coherent query on the
    same rays (issue 21 asks for half or more): eye rays through IntersectCoherent, as renders
    trace them; shadow rays through Occluded one at a time, as renders trace those of reflected
    rays' hits, and through OccludedCoherent, as they trace those of a batch of eye hits."""
    counts = list(dict.fromkeys((1, report["threads"])))
    lines = ["", "## The renderer's queries against pure Embree's fastest coherent query "
             "(bench/raw_rays, Mrays/s; share, and whether it is half or more)", "",
             "| scene | size | threads | eye: renderer coherent | pure coherent | share | "
             "shadow: renderer Occluded | renderer coherent | pure coherent | share Occluded | "
             "share coherent |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]

    def share(rate, pure):
        value = ratio(rate, pure)
        return "–" if value is None else f"{value:.2f} ({'yes' if value >= 0.5 else 'no'})"

    for e in report["scenes"]:
        kernel = e.get("kernel_mrays_s")
        if not kernel:
            continue
        for t in counts:
            eye = kernel.get(f"renderer-eye-coherent-{t}t")
            pure_eye, eye_kind = fastest_of(kernel, t, PURE_COHERENT_EYE)
            shadow = kernel.get(f"renderer-shadow-{t}t")
            shadow_coherent = kernel.get(f"renderer-shadow-coherent-{t}t")
            pure_shadow, shadow_kind = fastest_of(kernel, t, PURE_COHERENT_SHADOW)
            cells = [fmt(eye, 1), f"{fmt(pure_eye, 1)} ({eye_kind})" if pure_eye else "–",
                     share(eye, pure_eye), fmt(shadow, 1), fmt(shadow_coherent, 1),
                     f"{fmt(pure_shadow, 1)} ({shadow_kind})" if pure_shadow else "–",
                     share(shadow, pure_shadow), share(shadow_coherent, pure_shadow)]
            lines.append(f"| {e['scene']} | {e['size']} | {t} | " + " | ".join(cells) + " |")
    return lines


def markdown(report):
    lines = wall_table(report) + renderer_table(report)
    if any("error_vs_rtrace" in e for e in report["scenes"]):
        lines += error_table(report)
    if any("kernel_mrays_s" in e for e in report["scenes"]):
        lines += kernel_table(report) + kernel_query_table(report) + query_share_table(report)
    return "\n".join(lines) + "\n"


def resolve_tools(parser, args, tools):
    """Replaces each given program option of args by its absolute path; an error if not found."""
    for tool in tools:
        path = getattr(args, tool)
        if path:
            found = shutil.which(path)
            if not found:
                parser.error(f"{tool} not found: {path}")
            setattr(args, tool, str(Path(found).resolve()))


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("scenes", nargs="*", type=Path, default=DEFAULT_SCENES,
                        help="SFF scenes (default: ../shared/spd/default/*.sff); POV-Ray "
                             "renders the .pov beside each")
    parser.add_argument("--sfftrace", default=str(REPO / "build" / "sfftrace"),
                        help="the sfftrace binary (default: build/sfftrace)")
    parser.add_argument("--rtrace", help="the reference rtrace binary (not run when absent)")
    parser.add_argument("--povray", help="the POV-Ray binary (not run when absent)")
    parser.add_argument("--size", type=int, nargs="+", default=[1024],
                        help="image side(s) in pixels (default 1024)")
    parser.add_argument("--raw-rays", help="the bench/raw_rays binary: also measure the "
                        "kernel limit (not run when absent)")
    parser.add_argument("--kernel-repeat", type=int, default=1, metavar="N",
                        help="repetitions of each raw_rays benchmark, interleaved in random "
                             "order; the median is reported (default 1)")
    parser.add_argument("--repeat", type=int, default=3,
                        help="runs per renderer; the median is reported (default 3)")
    parser.add_argument("--threads", type=int, default=os.cpu_count(),
                        help="threads of the multi-threaded runs (default: all cores)")
    add_max_other_load_argument(parser)
    parser.add_argument("--out-dir", type=Path,
                        default=Path(tempfile.gettempdir()) / "sfftrace-bench",
                        help="images and logs")
    parser.add_argument("--json", type=Path, help="results file (default OUT_DIR/results.json)")
    parser.add_argument("--markdown", type=Path, help="also write the tables here")
    args = parser.parse_args()
    if not args.scenes:
        parser.error("no scenes given and none found under ../shared/spd/default")
    resolve_tools(parser, args, ("sfftrace", "rtrace", "povray", "raw_rays"))
    args.out_dir = args.out_dir.resolve()
    args.out_dir.mkdir(parents=True, exist_ok=True)
    if args.rtrace and not shutil.which("idiff"):
        parser.error("idiff (OpenImageIO tools) is needed to compare images")

    report = {"machine": machine_info(args.sfftrace), "repeat": args.repeat,
              "threads": args.threads, "scenes": []}
    for size in args.size:
        for scene in args.scenes:
            print(f"{scene} {size}x{size} ...", file=sys.stderr, flush=True)
            report["scenes"].append(bench_scene(args, scene.resolve(), size, args.out_dir))
    report["geomean_speedup_vs_rtrace"] = speedups_vs_rtrace(report)
    tables = markdown(report)
    print(tables)
    if args.markdown:
        args.markdown.write_text(tables)
    json_path = args.json or args.out_dir / "results.json"
    json_path.write_text(json.dumps(report, indent=1) + "\n")
    print(f"results: {json_path}", file=sys.stderr)


if __name__ == "__main__":
    main()
