#!/usr/bin/env python3
"""How sfftrace's cost grows: time and memory against image size and scene size, with plots.

    /usr/bin/python3 bench/scaling.py --rtrace /work/ref/bin/rtrace

(/usr/bin/python3: Debian's python3-matplotlib draws the plots; another python3 without
matplotlib stops at once and says so, unless --no-plots is given.)  The default run takes
about 30 minutes on a 2-core machine and writes docs/perf/scaling.md, docs/perf/scaling.json
and docs/perf/scaling_*.png.  Four parts, each selectable with --parts:

  resolution  SPD default scenes (--res-scenes) at --res-sizes pixels square: sfftrace with
              all threads, and rtrace when --rtrace is given.
  scenes      every SPD program at the sizes of --spd-sets (folders of ../shared/spd), at
              --scene-size: sfftrace and rtrace, with the primitive count (sfftrace --stats)
              on the x axis.
  generator   bench/gen_scene.py's N random spheres and N random triangles, N = --gen-counts,
              at --gen-size: read, build and render time, peak memory and Mrays/s; rtrace up to
              --rtrace-max-spheres / --rtrace-max-triangles (see the markdown for why it stops
              there), sfftrace above that once per N from --big-count on.  Scenes are written
              once into --out-dir/gen and reused.
  memory      bench/scene_memory on the generated scenes: bytes per primitive of the file
              text, the reader's Scene, the builder's RenderScene and the Embree scene, and of
              each container in them (needs the scene_memory target: cmake --build build).

Every renderer runs --repeat times, interleaved with the others, and the median is
reported; wall time (time.perf_counter around the child) and user+sys CPU time and peak RSS
(the child's rusage) are recorded for every run, as bench/run_bench.py does (its functions
are reused).  rtrace's own phase times are CPU seconds in steps of 0.01 s.  Before a part,
--max-other-load waits for the machine to quieten.  --plot-only JSON redraws the plots and
the markdown from a results file without running anything.

A quick check of the whole pipeline (about a minute):

    /usr/bin/python3 bench/scaling.py --rtrace /work/ref/bin/rtrace --repeat 1 \\
        --res-scenes tetra --res-sizes 256 512 --spd-sets 1 --gen-counts 1e3 1e4 \\
        --docs /tmp/scaling-docs
"""

import argparse
import datetime
import importlib.util
import json
import math
import os
import shlex
import statistics
import sys
import tempfile
import time
from pathlib import Path
from types import SimpleNamespace

sys.path.insert(0, str(Path(__file__).resolve().parent))
import gen_scene  # noqa: E402
import run_bench  # noqa: E402

REPO = run_bench.REPO
SPD = REPO.parent / "shared" / "spd"
PARTS = ("resolution", "scenes", "generator", "memory")
KINDS = ("spheres", "triangles")
MIB = 2.0**20


def have_matplotlib():
    return importlib.util.find_spec("matplotlib") is not None


def pyplot():
    """matplotlib.pyplot, imported only to draw: loaded, it would add ~50 MiB to this process,
    and a child's rusage peak starts from its parent's (see run_bench.wait_sampling_peak)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


MISSING_MATPLOTLIB = (
    "matplotlib is missing for {python}: install Debian's python3-matplotlib "
    "(apt-get install -y python3-matplotlib) and run this script with /usr/bin/python3, or give "
    "--no-plots (the tables are still written; --plot-only RESULTS.json draws the plots later)")


# ---------------------------------------------------------------------------------------------
# Measuring


def parse_sfftrace(log):
    """run_bench's parser plus the primitive count."""
    stats = run_bench.parse_sfftrace(log)
    stats["primitives"] = run_bench.number(r"^primitives\s+(\d+)", log)
    return stats


def summarise(runs):
    """run_bench.median_run plus the median user+sys time, the write time, the primitives."""
    summary = run_bench.median_run(runs)
    if summary.get("failed"):
        return summary
    ok = [r for r in runs if r["rc"] == 0]
    summary["cpu_s"] = statistics.median(r["user_s"] + r["sys_s"] for r in ok)
    summary["cpus_s"] = [r["user_s"] + r["sys_s"] for r in ok]
    writes = [r["stats"].get("write_s") for r in ok if r["stats"].get("write_s") is not None]
    summary["write_s"] = statistics.median(writes) if writes else None
    summary["primitives"] = ok[0]["stats"].get("primitives")
    summary["repeats"] = len(ok)
    return summary


def jobs_for(args, scene, size, stem, with_rtrace=True):
    """sfftrace with all threads and (optionally) rtrace, as run_bench.renderers builds them."""
    options = SimpleNamespace(sfftrace=args.sfftrace, threads=args.threads,
                              rtrace=args.rtrace if with_rtrace else None, povray=None)
    wanted = {f"sfftrace-{args.threads}t", "rtrace"}
    jobs = []
    for name, command, cwd, _image, parser in run_bench.renderers(
            options, scene, size, args.out_dir, stem):
        if name in wanted:
            jobs.append((name, command, cwd,
                         parse_sfftrace if name.startswith("sfftrace") else parser))
    return jobs


def measure(args, jobs, repeat, stem):
    """Runs the jobs `repeat` times, interleaved; returns {name: summary}, and the commands."""
    runs = {name: [] for name, *_ in jobs}
    for r in range(repeat):
        for name, command, cwd, parser in jobs:
            if args.max_other_load is not None:
                run_bench.wait_for_quiet(args.max_other_load)
            own_peak = run_bench.sfftrace_peak_mib if name.startswith("sfftrace") else None
            result = run_bench.run_timed(command, cwd, args.out_dir / f"{stem}_{name}_{r}.log",
                                         own_peak)
            result["stats"] = parser(result["log"]) if result["rc"] == 0 else {}
            runs[name].append(result)
            if result["rc"] != 0:
                tail = result["log"].strip().splitlines()[-1:] or ["?"]
                print(f"  warning: {stem} {name} exited with {result['rc']}: {tail[0]}",
                      file=sys.stderr)
    commands = {name: shlex.join(str(c) for c in command) for name, command, *_ in jobs}
    return {name: summarise(r) for name, r in runs.items()}, commands


def progress(text):
    print(f"[{time.strftime('%H:%M:%S')}] {text}", file=sys.stderr, flush=True)


def run_resolution(args, report):
    entries = report.setdefault("resolution", [])
    scenes = [SPD / "default" / f"{name}.sff" for name in args.res_scenes]
    for size in args.res_sizes:
        for scene in scenes:
            progress(f"resolution: {scene.stem} {size}x{size}")
            stem = f"res_{scene.stem}_{size}"
            results, commands = measure(args, jobs_for(args, scene, size, stem),
                                        args.repeat, stem)
            entries.append({"scene": scene.stem, "size": size, "pixels": size * size,
                            "results": results, "commands": commands})


def run_scenes(args, report):
    entries = report.setdefault("scenes", [])
    for folder in args.spd_sets:
        for scene in sorted((SPD / folder).glob("*.sff")):
            if args.programs and scene.stem not in args.programs:
                continue
            progress(f"scenes: {folder}/{scene.stem} {args.scene_size}x{args.scene_size}")
            stem = f"spd{folder}_{scene.stem}_{args.scene_size}"
            results, commands = measure(args, jobs_for(args, scene, args.scene_size, stem),
                                        args.repeat, stem)
            entries.append({"set": folder, "program": scene.stem, "size": args.scene_size,
                            "file_bytes": scene.stat().st_size, "results": results,
                            "commands": commands})


def generated_scene(args, kind, count):
    """The generator's scene for (kind, count), written once (its title line is checked)."""
    path = args.out_dir / "gen" / f"{kind}_{count}_seed{args.seed}.sff"
    title = gen_scene.header(kind, count, count).split("\n", 1)[0]
    if path.exists():
        with open(path, encoding="ascii") as f:
            if f.readline().rstrip("\n") == title:
                return path, None
    path.parent.mkdir(parents=True, exist_ok=True)
    progress(f"generator: writing {path.name}")
    start = time.perf_counter()
    rng = gen_scene.random.Random(args.seed)
    write = gen_scene.write_spheres if kind == "spheres" else gen_scene.write_triangles
    partial = path.with_suffix(".partial")
    with open(partial, "w", encoding="ascii", buffering=1 << 20) as out:
        write(out, count, rng)
    partial.replace(path)
    return path, time.perf_counter() - start


def available_memory_mib():
    return run_bench.number(r"^MemAvailable:\s+(\d+)", Path("/proc/meminfo").read_text()) / 1024


def predicted_peak_mib(entries, kind, count):
    """Peak memory at `count` extrapolated linearly from the largest run of the same kind."""
    done = [e for e in entries if e["kind"] == kind and e["count"] < count
            and not e["results"].get(f"sfftrace-{e['threads']}t", {}).get("failed", True)]
    if not done:
        return None
    last = max(done, key=lambda e: e["count"])
    peak = last["results"][f"sfftrace-{last['threads']}t"]["peak_mib"]
    return peak * count / last["count"]


def run_generator(args, report):
    entries = report.setdefault("generator", [])
    for kind in args.gen_kinds:
        rtrace_max = args.rtrace_max_spheres if kind == "spheres" else args.rtrace_max_triangles
        for count in args.gen_counts:
            entry = {"kind": kind, "count": count, "size": args.gen_size,
                     "threads": args.threads, "results": {}}
            predicted = predicted_peak_mib(entries, kind, count)
            available = available_memory_mib()
            if predicted and predicted > 0.8 * available:
                entry["skipped"] = (f"predicted peak {predicted:.0f} MiB (linear from the "
                                    f"previous N) exceeds 80 % of the {available:.0f} MiB "
                                    f"available")
                progress(f"generator: {kind} {count}: skipped, {entry['skipped']}")
                entries.append(entry)
                continue
            scene, gen_s = generated_scene(args, kind, count)
            entry.update({"scene": str(scene), "file_bytes": scene.stat().st_size,
                          "generate_s": gen_s, "predicted_peak_mib": predicted,
                          "available_mib": available})
            with_rtrace = bool(args.rtrace) and count <= rtrace_max
            repeat = args.repeat if count < args.big_count else args.big_repeat
            progress(f"generator: {kind} {count} at {args.gen_size}x{args.gen_size}, "
                     f"{repeat} run(s){', with rtrace' if with_rtrace else ''}")
            stem = f"gen_{kind}_{count}_{args.gen_size}"
            entry["results"], entry["commands"] = measure(
                args, jobs_for(args, scene, args.gen_size, stem, with_rtrace), repeat, stem)
            entry["repeat"] = repeat
            if args.rtrace and not with_rtrace:
                entry["rtrace_skipped"] = f"N > --rtrace-max-{kind} ({rtrace_max:g})"
            entries.append(entry)


def run_memory(args, report):
    entries = report.setdefault("memory", [])
    tool = Path(args.scene_memory)
    if not tool.exists():
        report["memory_error"] = f"{tool} is missing: build it with cmake --build build"
        progress(f"memory: {report['memory_error']}")
        return
    for kind in args.gen_kinds:
        for count in args.gen_counts:
            path = args.out_dir / "gen" / f"{kind}_{count}_seed{args.seed}.sff"
            if not path.exists():
                continue
            progress(f"memory: {path.name}")
            result = run_bench.run_timed([str(tool), str(path)], args.out_dir,
                                         args.out_dir / f"mem_{kind}_{count}.log")
            if result["rc"] != 0:
                entries.append({"kind": kind, "count": count, "failed": result["log"][-400:]})
                continue
            data = json.loads(result["log"])
            data.update({"kind": kind, "count": count, "peak_mib": result["peak_mib"],
                         "wall_s": result["wall_s"],
                         "cpu_s": result["user_s"] + result["sys_s"]})
            entries.append(data)


# ---------------------------------------------------------------------------------------------
# Analysis


def loglog_slope(points):
    """Least-squares slope of log y against log x, or None with fewer than two points."""
    points = [(math.log(x), math.log(y)) for x, y in points if x and y and x > 0 and y > 0]
    if len(points) < 2:
        return None
    mx = statistics.fmean(p[0] for p in points)
    my = statistics.fmean(p[1] for p in points)
    sxx = sum((p[0] - mx) ** 2 for p in points)
    if sxx == 0:
        return None
    return sum((p[0] - mx) * (p[1] - my) for p in points) / sxx


def value(summary, key):
    if not summary or summary.get("failed"):
        return None
    return summary.get(key)


def sff_name(report):
    return f"sfftrace-{report['threads']}t"


def fmt(v, digits=2):
    return run_bench.fmt(v, digits)


def fmt_count(n):
    exponent = math.log10(n) if n > 0 else 0
    return f"10^{exponent:.0f}" if n > 0 and exponent == int(exponent) else f"{n:g}"


def fmt_mib(v):
    return "–" if v is None else (f"{v:.0f}" if v >= 100 else f"{v:.1f}")


def failed_text(summary):
    if summary is None:
        return "not run"
    if summary.get("failed"):
        tail = [line for line in summary.get("log_tail", "").splitlines() if line.strip()]
        return f"failed: {tail[-1].strip()[:60]}" if tail else "failed"
    return None


# ---------------------------------------------------------------------------------------------
# Markdown


def machine_lines(report):
    m = report["machine"]
    load = report.get("load", {})
    return [
        f"Machine: {m['cpu']}, {m['cpus']} cores, {m['memory_gib']} GiB; "
        f"{m['sfftrace_version']} ({m['sfftrace']}, built {m['sfftrace_built']}), harness "
        f"{m['harness_git']}, run {m['date']}"
        + (f" to {report['finished']}" if report.get("finished") else "") + ".",
        "",
        f"Load: the machine was shared; its 1-minute load average was {fmt(load.get('start'))} "
        f"at the start and {fmt(load.get('end'))} at the end, and the 'other load' columns give "
        "the cores other work kept busy during each measurement (median over the repeats). "
        "Wall times therefore carry that noise; user+sys CPU time is the steadier figure.",
        "",
        "Command:",
        "",
        "```",
        report["command"],
        "```",
    ]


def resolution_lines(report):
    entries = report.get("resolution", [])
    if not entries:
        return []
    sff = sff_name(report)
    lines = ["", "### Time and memory against resolution", "",
             f"SPD default scenes, {sff} against rtrace (1 thread). Wall and user+sys CPU "
             "seconds of the whole run, render-only time (sfftrace: wall, rtrace: its own "
             "CPU count), peak resident memory, and sfftrace's render time per pixel.", "",
             "| scene | size | sfftrace wall s | CPU s | render s | ns/pixel | peak MiB | "
             "rtrace wall s | CPU s | trace s | peak MiB | rtrace/sfftrace wall | other load |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for e in sorted(entries, key=lambda e: (e["scene"], e["size"])):
        s, r = e["results"].get(sff), e["results"].get("rtrace")
        per_pixel = value(s, "render_s") and value(s, "render_s") / e["pixels"] * 1e9
        others = max((x.get("other_cores", 0.0) for x in e["results"].values()
                      if not x.get("failed")), default=0.0)
        rcells = (f"{fmt(value(r, 'wall_s'))} | {fmt(value(r, 'cpu_s'))} | "
                  f"{fmt(value(r, 'render_s'))} | {fmt_mib(value(r, 'peak_mib'))}"
                  if value(r, "wall_s") else f"{failed_text(r)} | | |")
        lines.append(
            f"| {e['scene']} | {e['size']}² | {fmt(value(s, 'wall_s'))} | "
            f"{fmt(value(s, 'cpu_s'))} | {fmt(value(s, 'render_s'))} | {fmt(per_pixel, 0)} | "
            f"{fmt_mib(value(s, 'peak_mib'))} | {rcells} | "
            f"{fmt(run_bench.ratio(value(r, 'wall_s'), value(s, 'wall_s')))} | {others:.2f} |")
    lines += ["", "Fitted exponents (slope of log time against log pixels over the sizes "
              "measured; 1 = cost proportional to pixels):", ""]
    for scene in dict.fromkeys(e["scene"] for e in entries):
        rows = [e for e in entries if e["scene"] == scene]
        cells = []
        for name, key in ((sff, "render_s"), (sff, "cpu_s"), ("rtrace", "render_s"),
                          ("rtrace", "cpu_s")):
            slope = loglog_slope([(e["pixels"], value(e["results"].get(name), key))
                                  for e in rows])
            if slope is not None:
                cells.append(f"{name} {key.replace('_s', '')} {slope:.2f}")
        lines.append(f"- {scene}: " + ", ".join(cells))
    return lines


def scene_lines(report):
    entries = report.get("scenes", [])
    if not entries:
        return []
    sff = sff_name(report)
    size = entries[0]["size"]
    lines = ["", "### Time and memory against scene size (SPD sizes)", "",
             f"Every SPD program at the sizes measured, {size}², sorted by program and "
             "primitive count (render primitives as sfftrace --stats counts them: a polygon is "
             "one). rtrace's read and enclose (bounding-volume build) and trace times are its "
             "own CPU seconds.", "",
             "| scene | primitives | file KiB | sfftrace wall s | CPU s | read+build s | "
             "render s | peak MiB | rtrace wall s | CPU s | read s | enclose s | trace s | "
             "peak MiB | rtrace/sfftrace wall |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]

    def key(e):
        return (e["program"], value(e["results"].get(sff), "primitives") or 0)

    for e in sorted(entries, key=key):
        s, r = e["results"].get(sff), e["results"].get("rtrace")
        setup = None
        if value(s, "read_s") is not None:
            setup = value(s, "read_s") + (value(s, "build_s") or 0.0)
        prims = value(s, "primitives")
        if value(r, "wall_s"):
            rcells = (f"{fmt(value(r, 'wall_s'))} | {fmt(value(r, 'cpu_s'))} | "
                      f"{fmt(value(r, 'read_s'))} | {fmt(value(r, 'build_s'))} | "
                      f"{fmt(value(r, 'render_s'))} | {fmt_mib(value(r, 'peak_mib'))}")
        else:
            rcells = f"{failed_text(r)} | | | | |"
        scells = (f"{fmt(value(s, 'wall_s'))} | {fmt(value(s, 'cpu_s'))} | {fmt(setup, 3)} | "
                  f"{fmt(value(s, 'render_s'))} | {fmt_mib(value(s, 'peak_mib'))}"
                  if value(s, "wall_s") else f"{failed_text(s)} | | | |")
        lines.append(
            f"| {e['set']}/{e['program']} | {'–' if prims is None else f'{prims:.0f}'} | "
            f"{e['file_bytes'] / 1024:.0f} | {scells} | {rcells} | "
            f"{fmt(run_bench.ratio(value(r, 'wall_s'), value(s, 'wall_s')))} |")
    points = [(value(e["results"].get(sff), "primitives"), e) for e in entries]
    lines += ["", "Fitted exponents over all programs and sizes (slope of log y against log "
              "primitives; the programs differ in what a pixel costs, so these are rough):", ""]
    for name, key, label in ((sff, "render_s", "sfftrace render time"),
                             (sff, "read_s", "sfftrace read time"),
                             (sff, "peak_mib", "sfftrace peak memory"),
                             ("rtrace", "render_s", "rtrace trace time"),
                             ("rtrace", "read_s", "rtrace read time"),
                             ("rtrace", "peak_mib", "rtrace peak memory")):
        slope = loglog_slope([(p, value(e["results"].get(name), key)) for p, e in points])
        if slope is not None:
            lines.append(f"- {label}: {slope:.2f}")
    return lines


def generator_lines(report):
    entries = report.get("generator", [])
    if not entries:
        return []
    sff = sff_name(report)
    size = entries[0]["size"]
    lines = ["", "### The generator: N random spheres and N random triangles", "",
             f"bench/gen_scene.py scenes (seed {report['args']['seed']}), {size}², {sff}; "
             "read, build (RenderScene and Embree BVH) and render are sfftrace's own wall "
             "times, Mrays/s is all rays over the render's wall time, bytes/prim is the growth "
             "of the peak resident memory from the smallest N, per added primitive. Scenes "
             "from N = "
             f"{fmt_count(report['args']['big_count'])} on ran "
             f"{report['args']['big_repeat']} time(s), the others {report['args']['repeat']}.",
             "",
             "| kind | N | file MiB | read s | read MiB/s | build s | render s | wall s | CPU s | "
             "peak MiB | bytes/prim | Mrays/s | rtrace wall s | CPU s | read s | enclose s | "
             "trace s | peak MiB | other load |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    smallest = {}
    for e in entries:
        s = e["results"].get(sff)
        if value(s, "peak_mib") and e["kind"] not in smallest:
            smallest[e["kind"]] = (e["count"], value(s, "peak_mib"))
    for e in entries:
        head = f"| {e['kind']} | {fmt_count(e['count'])} |"
        if e.get("skipped"):
            lines.append(f"{head} | not run: {e['skipped']} |||||||||||||||||")
            continue
        s, r = e["results"].get(sff), e["results"].get("rtrace")
        mib = e["file_bytes"] / MIB
        if value(s, "wall_s"):
            n0, peak0 = smallest[e["kind"]]
            marginal = ((value(s, "peak_mib") - peak0) * MIB / (e["count"] - n0)
                        if e["count"] > n0 else None)
            speed = run_bench.ratio(mib, value(s, "read_s"))
            scells = (f"{fmt(value(s, 'read_s'))} | {fmt(speed, 1)} | "
                      f"{fmt(value(s, 'build_s'))} | "
                      f"{fmt(value(s, 'render_s'))} | {fmt(value(s, 'wall_s'))} | "
                      f"{fmt(value(s, 'cpu_s'))} | {fmt_mib(value(s, 'peak_mib'))} | "
                      f"{fmt(marginal, 0)} | {fmt(value(s, 'mrays_s'))}")
        else:
            scells = f"{failed_text(s)} | | | | | | | |"
        if value(r, "wall_s"):
            rcells = (f"{fmt(value(r, 'wall_s'))} | {fmt(value(r, 'cpu_s'))} | "
                      f"{fmt(value(r, 'read_s'))} | {fmt(value(r, 'build_s'))} | "
                      f"{fmt(value(r, 'render_s'))} | {fmt_mib(value(r, 'peak_mib'))}")
        elif r is None:
            rcells = f"not run ({e.get('rtrace_skipped', 'no --rtrace')}) | | | | |"
        else:
            rcells = f"{failed_text(r)} | | | | |"
        others = max((x.get("other_cores", 0.0) for x in e["results"].values()
                      if not x.get("failed")), default=0.0)
        lines.append(f"{head} {mib:.1f} | {scells} | {rcells} | {others:.2f} |")
    lines += ["", "Fitted exponents (slope of log y against log N, sfftrace, from N = 10^4 on "
              "where fixed costs no longer dominate):", ""]
    for kind in dict.fromkeys(e["kind"] for e in entries):
        rows = [e for e in entries if e["kind"] == kind and e["count"] >= 1e4
                and not e.get("skipped")]
        cells = []
        for key in ("read_s", "build_s", "render_s", "peak_mib"):
            slope = loglog_slope([(e["count"], value(e["results"].get(sff), key))
                                  for e in rows])
            if slope is not None:
                cells.append(f"{key.replace('_s', '').replace('_mib', '')} {slope:.2f}")
        rrows = [e for e in entries if e["kind"] == kind and value(e["results"].get("rtrace"),
                                                                  "wall_s")]
        for key in ("read_s", "build_s", "render_s"):
            slope = loglog_slope([(e["count"], value(e["results"].get("rtrace"), key))
                                  for e in rrows if e["count"] >= 1e4])
            if slope is not None:
                cells.append(f"rtrace {key.replace('_s', '').replace('build', 'enclose')} "
                             f"{slope:.2f}")
        lines.append(f"- {kind}: " + ", ".join(cells))
    made = [e for e in entries if e.get("generate_s")]
    if made:
        lines += ["", "Writing the scenes (gen_scene.py, in this run): " + ", ".join(
            f"{e['kind']} {fmt_count(e['count'])} {e['generate_s']:.0f} s" for e in made) + "."]
    return lines


PHASE_LABELS = {
    "ReadTextFile (the text alone, then freed)": "file text",
    "ReadSffFile (Scene)": "reader (Scene)",
    "BuildRenderScene (RenderScene)": "builder (RenderScene)",
    "EmbreeScene (BVH and buffers)": "Embree scene",
}


def memory_lines(report):
    entries = [e for e in report.get("memory", []) if not e.get("failed")]
    if not entries:
        return [] if not report.get("memory_error") else ["", report["memory_error"]]
    lines = ["", "### Memory per primitive, phase by phase (bench/scene_memory)", "",
             "Resident memory per primitive: the peak while a phase ran and what it kept "
             "when it ended (VmHWM, reset before each phase, and VmRSS; glibc reuses memory "
             "freed by an earlier phase, so a phase can show less than it allocates). "
             "'peak MiB' is the whole process.", "",
             "| kind | N | file B/prim | text peak | reader peak | reader kept | builder peak | "
             "builder kept | Embree peak | Embree kept | all kept B/prim | peak MiB |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for e in entries:
        n = e["primitives"]
        phases = {PHASE_LABELS.get(p["phase"]): p for p in e["phases"]}

        def cell(label, key):
            p = phases.get(label)
            return "–" if p is None else f"{p[key] / n:.0f}"

        kept = sum(phases[label]["lasting_growth"] for label in
                   ("reader (Scene)", "builder (RenderScene)", "Embree scene") if label in phases)
        lines.append(
            f"| {e['kind']} | {fmt_count(e['count'])} | {e['file_bytes'] / n:.0f} | "
            f"{cell('file text', 'peak_growth')} | {cell('reader (Scene)', 'peak_growth')} | "
            f"{cell('reader (Scene)', 'lasting_growth')} | "
            f"{cell('builder (RenderScene)', 'peak_growth')} | "
            f"{cell('builder (RenderScene)', 'lasting_growth')} | "
            f"{cell('Embree scene', 'peak_growth')} | {cell('Embree scene', 'lasting_growth')} | "
            f"{kept / n:.0f} | {fmt_mib(e['peak_mib'])} |")
    for kind in dict.fromkeys(e["kind"] for e in entries):
        e = max((x for x in entries if x["kind"] == kind), key=lambda x: x["count"])
        n = e["primitives"]
        lines += ["", f"Containers of the Scene and RenderScene, {kind}, N = "
                  f"{fmt_count(e['count'])} (bytes per primitive: used = size × sizeof, "
                  "reserved = what the allocations hold, capacity and malloc rounding "
                  "included):", "", "| container | used | reserved | allocations |",
                  "|---|---|---|---|"]
        for part in ("scene_containers", "render_containers"):
            for name, t in e[part].items():
                if t["reserved"]:
                    lines.append(f"| {'Scene' if part == 'scene_containers' else 'RenderScene'}"
                                 f": {name} | {t['used'] / n:.1f} | {t['reserved'] / n:.1f} | "
                                 f"{t['allocations']:.0f} |")
        lines.append(f"| all Scene containers | | {e['scene_containers_total'] / n:.1f} | |")
        lines.append(f"| all RenderScene containers | | "
                     f"{e['render_containers_total'] / n:.1f} | |")
        sizes = ", ".join(f"{k} {v}" for k, v in e["sizeof"].items())
        lines += ["", f"sizeof: {sizes}."]
    return lines


def plot_lines(report):
    plots = report.get("plots", [])
    if not plots:
        return [] if not report.get("plot_error") else ["", f"No plots: {report['plot_error']}"]
    return [""] + [f"![{Path(p).stem}]({Path(p).name})" for p in plots]


def markdown(report, notes):
    lines = ["## How cost grows", "",
             "Generated by bench/scaling.py from scaling.json in this folder; the numbers are "
             "medians over the repeats.", ""]
    lines += machine_lines(report)
    lines += resolution_lines(report) + scene_lines(report) + generator_lines(report)
    lines += memory_lines(report) + plot_lines(report)
    if notes:
        lines += ["", notes.rstrip()]
    return "\n".join(lines) + "\n"


# ---------------------------------------------------------------------------------------------
# Plots


def plot_all(plt, report, folder):
    """Draws the PNGs into folder; returns their paths."""
    sff = sff_name(report)
    paths = []

    def save(fig, name):
        path = folder / name
        fig.tight_layout()
        fig.savefig(path, dpi=110)
        plt.close(fig)
        paths.append(str(path))

    def series(rows, x, name, key):
        pts = [(x(e), value(e["results"].get(name), key)) for e in rows]
        pts = [(a, b) for a, b in pts if a and b]
        return [a for a, _ in pts], [b for _, b in pts]

    res = report.get("resolution", [])
    if res:
        fig, axes = plt.subplots(1, 3, figsize=(15, 4.6))
        for i, scene in enumerate(dict.fromkeys(e["scene"] for e in res)):
            rows = sorted((e for e in res if e["scene"] == scene), key=lambda e: e["pixels"])
            color = f"C{i}"
            for name, style, label in ((sff, "-o", "sfftrace"), ("rtrace", "--s", "rtrace")):
                x, y = series(rows, lambda e: e["pixels"], name, "wall_s")
                if x:
                    axes[0].loglog(x, y, style, color=color, label=f"{scene} {label}")
                x, y = series(rows, lambda e: e["pixels"], name, "render_s")
                if x:
                    axes[1].loglog(x, [b / a * 1e9 for a, b in zip(x, y)], style, color=color,
                                   label=f"{scene} {label}")
                x, y = series(rows, lambda e: e["pixels"], name, "peak_mib")
                if x:
                    axes[2].loglog(x, y, style, color=color, label=f"{scene} {label}")
        axes[0].set(title="Wall time (whole run)", xlabel="pixels", ylabel="s")
        axes[1].set(title="Render time per pixel (rtrace: CPU)", xlabel="pixels",
                    ylabel="ns / pixel")
        axes[2].set(title="Peak memory", xlabel="pixels", ylabel="MiB")
        for ax in axes:
            ax.grid(True, which="both", alpha=0.3)
        axes[0].legend(fontsize=7)
        save(fig, "scaling_resolution.png")

    scn = report.get("scenes", [])
    if scn:
        fig, axes = plt.subplots(1, 3, figsize=(15, 4.6))
        programs = list(dict.fromkeys(sorted(e["program"] for e in scn)))
        for i, program in enumerate(programs):
            rows = sorted((e for e in scn if e["program"] == program),
                          key=lambda e: value(e["results"].get(sff), "primitives") or 0)
            color = f"C{i % 10}"
            prim = {id(e): value(e["results"].get(sff), "primitives") for e in rows}
            for name, style, label in ((sff, "-o", "sfftrace"), ("rtrace", "--s", "rtrace")):
                for ax, key in ((axes[0], "wall_s"), (axes[1], "render_s"),
                                (axes[2], "peak_mib")):
                    x, y = series(rows, lambda e: prim[id(e)], name, key)
                    if x:
                        ax.loglog(x, y, style, color=color, markersize=4,
                                  label=f"{program}" if name == sff and key == "wall_s" else None)
        axes[0].set(title="Wall time (whole run)", xlabel="primitives", ylabel="s")
        axes[1].set(title="Render time (rtrace: CPU)", xlabel="primitives", ylabel="s")
        axes[2].set(title="Peak memory", xlabel="primitives", ylabel="MiB")
        for ax in axes:
            ax.grid(True, which="both", alpha=0.3)
        axes[0].legend(fontsize=7, title="solid sfftrace, dashed rtrace", title_fontsize=7)
        save(fig, "scaling_scenes.png")

    gen = [e for e in report.get("generator", []) if not e.get("skipped")]
    if gen:
        fig, axes = plt.subplots(1, 3, figsize=(15, 4.6))
        for k, kind in enumerate(dict.fromkeys(e["kind"] for e in gen)):
            rows = [e for e in gen if e["kind"] == kind]
            marker = "o" if kind == "spheres" else "^"
            for j, (key, label) in enumerate((("read_s", "read"), ("build_s", "build"),
                                              ("render_s", "render"), ("wall_s", "wall"))):
                x, y = series(rows, lambda e: e["count"], sff, key)
                if x:
                    axes[k].loglog(x, y, f"-{marker}", color=f"C{j}", label=f"sfftrace {label}")
            for j, (key, label) in enumerate((("read_s", "read"), ("build_s", "enclose"),
                                              ("render_s", "trace"), ("wall_s", "wall"))):
                x, y = series(rows, lambda e: e["count"], "rtrace", key)
                if x:
                    axes[k].loglog(x, y, "--s", color=f"C{j}", alpha=0.7,
                                   label=f"rtrace {label}")
            axes[k].set(title=f"N random {kind}: time", xlabel="N", ylabel="s")
            axes[k].grid(True, which="both", alpha=0.3)
            axes[k].legend(fontsize=7)
            for name, style in ((sff, "-"), ("rtrace", "--")):
                x, y = series(rows, lambda e: e["count"], name, "peak_mib")
                if x:
                    axes[2].loglog(x, y, f"{style}{marker}",
                                   label=f"{'sfftrace' if name == sff else 'rtrace'} {kind}")
        axes[2].set(title="Peak memory", xlabel="N", ylabel="MiB")
        axes[2].grid(True, which="both", alpha=0.3)
        axes[2].legend(fontsize=7)
        save(fig, "scaling_generator.png")

        fig, ax = plt.subplots(figsize=(6, 4.2))
        for kind in dict.fromkeys(e["kind"] for e in gen):
            rows = [e for e in gen if e["kind"] == kind]
            for name, style in ((sff, "-o"), ("rtrace", "--s")):
                x, y = series(rows, lambda e: e["count"], name, "mrays_s")
                if x:
                    ax.semilogx(x, y, style,
                                label=f"{'sfftrace' if name == sff else 'rtrace'} {kind}")
        ax.set(title="Ray rate against N (render wall time; rtrace: CPU)", xlabel="N",
               ylabel="Mrays/s")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7)
        save(fig, "scaling_mrays.png")

    mem = [e for e in report.get("memory", []) if not e.get("failed")]
    if mem:
        # Below 10^4 primitives the fixed cost (Embree's own allocations, a few MiB) dominates.
        big = [e for e in mem if e["count"] >= 1e4] or mem
        fig, axes = plt.subplots(1, 2, figsize=(13, 4.6))
        labels = ("file text", "reader (Scene)", "builder (RenderScene)", "Embree scene")
        kinds = list(dict.fromkeys(e["kind"] for e in big))
        for kind in kinds:
            rows = sorted((e for e in big if e["kind"] == kind), key=lambda e: e["count"])
            x = [e["count"] for e in rows]
            style = "-o" if kind == "spheres" else "--^"
            for j, label in enumerate(labels):
                y = []
                for e in rows:
                    p = {PHASE_LABELS.get(q["phase"]): q for q in e["phases"]}.get(label)
                    key = "peak_growth" if label == "file text" else "lasting_growth"
                    y.append(p[key] / e["primitives"] if p else float("nan"))
                axes[0].semilogx(x, y, style, color=f"C{j}", label=f"{kind}: {label}")
            axes[0].semilogx(x, [e["peak_mib"] * MIB / e["primitives"] for e in rows], style,
                             color="k", label=f"{kind}: process peak")
        axes[0].set(title="Resident bytes per primitive (text: its peak; others: kept)",
                    xlabel="N", ylabel="bytes / primitive", ylim=(0, None))
        axes[0].grid(True, which="both", alpha=0.3)
        axes[0].legend(fontsize=6, ncol=2)
        # What the largest scene of each kind keeps, phase on phase, against its peak.
        for i, kind in enumerate(kinds):
            e = max((x for x in big if x["kind"] == kind), key=lambda x: x["count"])
            phases = {PHASE_LABELS.get(q["phase"]): q for q in e["phases"]}
            bottom = 0.0
            for j, label in enumerate(labels[1:], start=1):
                if label in phases:
                    h = phases[label]["lasting_growth"] / e["primitives"]
                    axes[1].bar(i, h, bottom=bottom, color=f"C{j}", width=0.5,
                                label=f"{label}, kept" if i == 0 else None)
                    bottom += h
            reader = phases.get("reader (Scene)")
            if reader:
                axes[1].plot([i - 0.3, i + 0.3], [reader["peak_growth"] / e["primitives"]] * 2,
                             color="C1", linestyle=":", linewidth=2,
                             label="reader's own peak" if i == 0 else None)
            axes[1].plot([i - 0.3, i + 0.3], [e["peak_mib"] * MIB / e["primitives"]] * 2,
                         color="k", linewidth=2, label="process peak" if i == 0 else None)
        axes[1].set_xticks(range(len(kinds)))
        axes[1].set_xticklabels([f"{k}, N = {fmt_count(max(x['count'] for x in big if x['kind'] == k))}"
                                 for k in kinds])
        axes[1].set(title="Where the bytes per primitive go (largest N)",
                    ylabel="bytes / primitive")
        axes[1].grid(True, axis="y", alpha=0.3)
        axes[1].legend(fontsize=7)
        save(fig, "scaling_memory.png")
    return paths


# ---------------------------------------------------------------------------------------------


def write_outputs(report, args):
    docs = args.docs
    docs.mkdir(parents=True, exist_ok=True)
    report.pop("plots", None)
    if args.no_plots:
        report.pop("plot_error", None)
    elif have_matplotlib():
        report["plots"] = plot_all(pyplot(), report, docs)
        report.pop("plot_error", None)
    else:
        report["plot_error"] = MISSING_MATPLOTLIB.format(python=sys.executable)
    notes = args.notes.read_text() if args.notes and args.notes.exists() else ""
    (docs / "scaling.md").write_text(markdown(report, notes))
    (docs / "scaling.json").write_text(json.dumps(report, indent=1) + "\n")
    progress(f"wrote {docs / 'scaling.md'} and {docs / 'scaling.json'}"
             + (f" and {len(report.get('plots', []))} plot(s)" if report.get("plots") else ""))


def count_arg(text):
    count = int(float(text))
    if count < 1:
        raise argparse.ArgumentTypeError("counts must be at least 1")
    return count


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter,
                                     epilog="\n\n".join(__doc__.split("\n\n")[1:]))
    parser.add_argument("--parts", nargs="+", choices=PARTS, default=list(PARTS))
    parser.add_argument("--sfftrace", default=str(REPO / "build" / "sfftrace"))
    parser.add_argument("--rtrace", help="the reference rtrace binary (not run when absent)")
    parser.add_argument("--scene-memory", default=str(REPO / "build" / "bench" / "scene_memory"),
                        help="the bench/scene_memory binary (default: build/bench/scene_memory)")
    parser.add_argument("--threads", type=int, default=os.cpu_count(),
                        help="sfftrace's threads (default: all cores)")
    parser.add_argument("--repeat", type=int, default=3,
                        help="runs per renderer and point, median reported (default 3)")
    parser.add_argument("--res-scenes", nargs="+", default=["balls", "teapot", "rings", "tetra"],
                        help="SPD default scenes of the resolution part")
    parser.add_argument("--res-sizes", nargs="+", type=int, default=[256, 512, 1024, 2048])
    parser.add_argument("--spd-sets", nargs="+", default=["1", "2", "3", "default"],
                        help="folders of ../shared/spd for the scene-size part")
    parser.add_argument("--programs", nargs="+",
                        help="only these SPD programs in the scene-size part (default: all)")
    parser.add_argument("--scene-size", type=int, default=512,
                        help="image side of the scene-size part (default 512)")
    parser.add_argument("--gen-kinds", nargs="+", choices=KINDS, default=list(KINDS))
    parser.add_argument("--gen-counts", nargs="+", type=count_arg,
                        default=[1000, 10000, 100000, 1000000, 10000000],
                        help="N of the generator part (1e6 is accepted)")
    parser.add_argument("--gen-size", type=int, default=512,
                        help="image side of the generator part (default 512)")
    parser.add_argument("--seed", type=int, default=1, help="gen_scene.py's seed")
    parser.add_argument("--big-count", type=count_arg, default=1000000,
                        help="from this N on, run --big-repeat times (default 1e6)")
    parser.add_argument("--big-repeat", type=int, default=1)
    parser.add_argument("--rtrace-max-spheres", type=count_arg, default=1000000,
                        help="largest N of spheres given to rtrace (default 1e6: its "
                             "shell-sort enclosing grows like N^1.4, 10^7 would take ~10 min)")
    parser.add_argument("--rtrace-max-triangles", type=count_arg, default=10000,
                        help="largest N of triangles given to rtrace (default 1e4: its "
                             "polygon reader is quadratic in a block's vertices)")
    run_bench.add_max_other_load_argument(parser)
    parser.add_argument("--out-dir", type=Path,
                        default=Path(tempfile.gettempdir()) / "sfftrace-scaling",
                        help="generated scenes, images and logs")
    parser.add_argument("--docs", type=Path, default=REPO / "docs" / "perf",
                        help="where scaling.md, scaling.json and the PNGs go (default docs/perf)")
    parser.add_argument("--notes", type=Path, default=REPO / "docs" / "perf" / "scaling-notes.md",
                        help="hand-written notes appended to scaling.md when the file exists")
    parser.add_argument("--no-plots", action="store_true", help="tables only")
    parser.add_argument("--plot-only", type=Path, metavar="JSON",
                        help="redraw plots and markdown from a scaling.json; runs nothing")
    args = parser.parse_args()

    if not args.no_plots and not have_matplotlib():
        parser.error(MISSING_MATPLOTLIB.format(python=sys.executable))

    if args.plot_only:
        report = json.loads(args.plot_only.read_text())
        write_outputs(report, args)
        return

    run_bench.resolve_tools(parser, args, ("sfftrace", "rtrace"))
    args.out_dir = args.out_dir.resolve()
    args.out_dir.mkdir(parents=True, exist_ok=True)
    args.gen_counts = sorted(set(args.gen_counts))

    report = {"machine": run_bench.machine_info(args.sfftrace),
              "command": shlex.join([Path(sys.executable).as_posix(),
                                     *[a if a != str(REPO) else "." for a in sys.argv]]),
              "args": {k: (str(v) if isinstance(v, Path) else v) for k, v in vars(args).items()},
              "threads": args.threads, "load": {"start": os.getloadavg()[0]}}
    started = time.perf_counter()
    runners = {"resolution": run_resolution, "scenes": run_scenes,
               "generator": run_generator, "memory": run_memory}
    try:
        for part in PARTS:
            if part in args.parts:
                runners[part](args, report)
    except KeyboardInterrupt:
        report["interrupted"] = True
        progress("interrupted: writing what was measured")
    report["load"]["end"] = os.getloadavg()[0]
    report["finished"] = datetime.datetime.now().isoformat(timespec="seconds")
    report["elapsed_s"] = time.perf_counter() - started
    write_outputs(report, args)
    progress(f"done in {report['elapsed_s'] / 60:.1f} min")


if __name__ == "__main__":
    main()
