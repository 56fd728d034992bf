#!/usr/bin/env python3
"""How sfftrace's reading and building grow with the size of ONE input structure.

    bench/input_scaling.py --bin build/sfftrace
    bench/input_scaling.py --bin /tmp/before/sfftrace --max 1e5 --timeout 60 \\
        --json /tmp/input_scaling_before.json > /tmp/input_scaling_before.md
    bench/input_scaling.py --structures polygon,csg_chain --sizes 1e3 3e3 1e4 --repeat 3

Each structure below is one scene file holding a single structure of n elements (plus the
minimal header of its language), written for n = 10^3, 10^4, 10^5, 10^6 (--max caps n, --sizes
picks explicit sizes).  The generator streams its output in chunks, so 10^6 needs no more than
~20 MiB of this process's memory (the largest file, triangle_objects at 10^6, is ~100 MiB on
disk; each scene is deleted once it has been run, unless --keep is given).

  triangle_block    one triangle block (object 6) of n small triangles on a grid in z = 0
  triangle_objects  the same n triangles as n one-triangle blocks
  polygon           one polygon (object 5) of n vertices on a star (radius 3 and 2.5
                    alternating, counter-clockwise); its index line is one line of ~7n bytes
  polygon_block     one polygon block of n/4 quads sharing a pool of n vertices
  spheres           n spheres on a grid: the linear reference
  csg_chain         a CSG union chain nested n deep (past the renderer's nesting limit it is
                    expected to be refused with an error, which is reported)
  scn_identifier    an SCN scene whose surface colour is an identifier of n letters (expected to
                    fail with "cannot find COLOR"; the point is that the error comes quickly)
  scn_spheres       an SCN scene of n spheres
  nff_polygon       an NFF scene of one polygon (p n) of n star vertices
  text_long_line    an SFF scene of one sphere whose line ends in a comment: a line of n bytes

Every scene is rendered once per size (--repeat K: the median of K runs) in a temporary folder
as `BIN -q --size 16x16 --stats SCENE -o OUT.ppm`; the `time read` and `time build` lines of
--stats and the wall time of the whole process (time.perf_counter around it, so it includes
the start-up, a 16x16 render and the image write) are recorded.  The report gives, per
structure, the times at every size and the fitted exponent: the least-squares slope of
log(time) against log(n) over the sizes whose time is above 5 ms (the sizes used are named;
fewer than two give no exponent).  The wall-time exponent is fitted over the runs that
succeeded; a structure whose runs were all refused with an error gets the exponent of its error
path instead, marked so.  Wall time carries a constant start-up cost of ~10-20 ms, so its
exponent under-reads at small n: read and build are the figures to watch (one run of a few ms
is noisy on a shared machine; use --repeat).

A run that takes longer than --timeout seconds (default 120) is killed and reported as a
timeout, and the larger sizes of that structure are skipped, so a quadratic path cannot keep
the benchmark running for hours.  A run that exits non-zero is reported with the first line of
its stderr (or as the signal that killed it), and the larger sizes are still run.  As a sanity
check, the report counts the pixels of the 16x16 image that differ from its corner pixel (the
geometry stays within |x|, |y| <= ~4.2 of the 5.77 in view, so the corners see the background):
a structure that parsed but drew nothing shows 0.

The Markdown report goes to stdout (progress to stderr); --json FILE writes the same data as
JSON.  Python 3 standard library only.
"""

import argparse
import datetime
import json
import math
import os
import platform
import shlex
import shutil
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
SIZES = (1000, 10000, 100000, 1000000)
# Records per write() call.
CHUNK = 10000
# Times at or below this are left out of the exponent fits.
FIT_FLOOR_S = 0.005
# The geometry fills the square |x|, |y| <= EXTENT in the plane z = 0; the eye at (0, 0, 10)
# with half-angles of 30 degrees sees |x|, |y| <= 5.77 there, so the image corners stay empty.
EXTENT = 4.0

SFF_HEADER = """View
0 0 10
0 0 0
0 1 0
30 30
Colors
0.2 0.3 0.4
0.1 0.1 0.1
Lights
1 5 5 10 1 1 1

Surfaces
1 0.8 0.2 0.2 0.8 0.7 0.7 0.2 0.3 0.3 30 0.8 0 0 0

Objects
"""

NFF_HEADER = """v
from 0 0 10
at 0 0 0
up 0 1 0
angle 60
hither 1
resolution 16 16
b 0.2 0.3 0.4
l 5 5 10
f 0.8 0.2 0.2 0.8 0.2 30 0 1
"""


# ---------------------------------------------------------------------------------------------
# Scene writers: each writes its scene of n elements to `out`, streamed in chunks.


def chunked(out, count, line):
    """Writes line(i) for i in range(count), CHUNK lines per write()."""
    for start in range(0, count, CHUNK):
        out.write("".join(line(i) for i in range(start, min(count, start + CHUNK))))


def grid(count):
    """(side, cell): a side x side grid of square cells of width `cell` covering the square."""
    side = max(1, math.ceil(math.sqrt(count)))
    return side, 2.0 * EXTENT / side


def cell_corner(i, side, cell):
    return -EXTENT + (i % side) * cell, -EXTENT + (i // side) * cell


def star_vertex(k, count):
    """Vertex k of the n-pointed star: radius 3 and 2.5 alternating, counter-clockwise."""
    angle = 2.0 * math.pi * k / count
    radius = 3.0 if k % 2 == 0 else 2.5
    return radius * math.cos(angle), radius * math.sin(angle)


def triangle_lines(i, side, cell):
    """One triangle record (3 lines of vertex and normal) in cell i of the grid."""
    x, y = cell_corner(i, side, cell)
    d = 0.8 * cell
    return (f"{x:.7f} {y:.7f} 0 0 0 1\n"
            f"{x + d:.7f} {y:.7f} 0 0 0 1\n"
            f"{x:.7f} {y + d:.7f} 0 0 0 1\n")


def write_triangle_block(out, n):
    side, cell = grid(n)
    out.write(SFF_HEADER)
    out.write("6 1 1.0 0 0 0 1 1 1 -\n")
    chunked(out, n, lambda i: triangle_lines(i, side, cell))
    out.write("\n\n")


def write_triangle_objects(out, n):
    side, cell = grid(n)
    out.write(SFF_HEADER)
    chunked(out, n, lambda i: "6 1 1.0 0 0 0 1 1 1 -\n" + triangle_lines(i, side, cell) + "\n")
    out.write("\n")


def write_polygon(out, n):
    out.write(SFF_HEADER)
    out.write("5 1 1.0 0 0 0 1 1 1 -\n")
    out.write(str(n))
    chunked(out, n, lambda i: f" {i + 1}")
    out.write("\n\n")
    chunked(out, n, lambda k: "{:.7f} {:.7f} 0\n".format(*star_vertex(k, n)))
    out.write("\n\n")


def write_polygon_block(out, n):
    quads = max(1, n // 4)
    side, cell = grid(quads)
    d = 0.8 * cell
    out.write(SFF_HEADER)
    out.write("5 1 1.0 0 0 0 1 1 1 -\n")
    chunked(out, quads, lambda q: f"4 {4 * q + 1} {4 * q + 2} {4 * q + 3} {4 * q + 4}\n")
    out.write("\n")

    def corners(q):
        x, y = cell_corner(q, side, cell)
        return (f"{x:.7f} {y:.7f} 0\n{x + d:.7f} {y:.7f} 0\n"
                f"{x + d:.7f} {y + d:.7f} 0\n{x:.7f} {y + d:.7f} 0\n")
    chunked(out, quads, corners)
    out.write("\n\n")


def sphere_centre(i, side, cell):
    x, y = cell_corner(i, side, cell)
    # Nearly touching (radius 0.49 of the cell), and off the cells' centres by 0.3 cell so that
    # the grid is not symmetric about the image centre: with centred cells the 16x16 corner rays
    # all fall into the gaps at n = 10^4.
    return x + 0.8 * cell, y + 0.8 * cell, 0.49 * cell


def write_spheres(out, n):
    side, cell = grid(n)
    out.write(SFF_HEADER)
    chunked(out, n, lambda i: "1 1 1.0 {:.7f} {:.7f} 0 {:.7g}\n".format(
        *sphere_centre(i, side, cell)))
    out.write("\n")


def write_csg_chain(out, n):
    out.write(SFF_HEADER)
    chunked(out, n, lambda i: "66 0 0 0 0\n")
    out.write("1 1 1 0 0 0 1\n")
    chunked(out, n, lambda i: "66 1\n1 1 1 0 0 0 0.8\n66 2\n")
    out.write("\n")


def write_scn_identifier(out, n):
    out.write("eye 0 0 10\nsurface matte ")
    for start in range(0, n, CHUNK * 10):
        out.write("a" * (min(n, start + CHUNK * 10) - start))
    out.write("\nsphere 0 0 0 1\n")


def write_scn_spheres(out, n):
    side, cell = grid(n)
    out.write("eye 0 0 10\nsurface matte white\n")
    chunked(out, n, lambda i: "sphere {:.7f} {:.7f} 0 {:.7g}\n".format(
        *sphere_centre(i, side, cell)))


def write_nff_polygon(out, n):
    out.write(NFF_HEADER)
    out.write(f"p {n}\n")
    chunked(out, n, lambda k: "{:.7f} {:.7f} 0\n".format(*star_vertex(k, n)))


TEXT_RECORD = "1 1 1.0 0 0 0 1 - "


def write_text_long_line(out, n):
    """The sphere's line is exactly n bytes (without its newline) when n > len(TEXT_RECORD)."""
    out.write(SFF_HEADER)
    out.write(TEXT_RECORD)
    rest = max(1, n - len(TEXT_RECORD))
    for start in range(0, rest, CHUNK * 10):
        out.write("c" * (min(rest, start + CHUNK * 10) - start))
    out.write("\n\n")


STRUCTURES = {
    "triangle_block": (".sff", write_triangle_block),
    "triangle_objects": (".sff", write_triangle_objects),
    "polygon": (".sff", write_polygon),
    "polygon_block": (".sff", write_polygon_block),
    "spheres": (".sff", write_spheres),
    "csg_chain": (".sff", write_csg_chain),
    "scn_identifier": (".scn", write_scn_identifier),
    "scn_spheres": (".scn", write_scn_spheres),
    "nff_polygon": (".nff", write_nff_polygon),
    "text_long_line": (".sff", write_text_long_line),
}


# ---------------------------------------------------------------------------------------------
# Running


def progress(text):
    print(f"[{time.strftime('%H:%M:%S')}] {text}", file=sys.stderr, flush=True)


def stat_seconds(stdout, name):
    """The seconds of the --stats line `time NAME   X s`, or None."""
    for line in stdout.splitlines():
        words = line.split()
        if len(words) >= 3 and words[0] == "time" and words[1] == name:
            try:
                return float(words[2])
            except ValueError:
                return None
    return None


def stat_words(stdout, name):
    for line in stdout.splitlines():
        if line.startswith(name):
            return line[len(name):].split()
    return []


def signal_name(number):
    try:
        return signal.Signals(number).name
    except ValueError:
        return f"signal {number}"


def pixels_hit(path):
    """Pixels of a P6 image that differ from its top-left pixel, and the pixel count."""
    try:
        data = path.read_bytes()
    except OSError:
        return None, None
    fields, pos = [], 0
    while len(fields) < 4 and pos < len(data):
        while pos < len(data) and data[pos:pos + 1].isspace():
            pos += 1
        if data[pos:pos + 1] == b"#":
            while pos < len(data) and data[pos:pos + 1] != b"\n":
                pos += 1
            continue
        start = pos
        while pos < len(data) and not data[pos:pos + 1].isspace():
            pos += 1
        fields.append(data[start:pos])
    if len(fields) < 4 or fields[0] != b"P6":
        return None, None
    width, height = int(fields[1]), int(fields[2])
    pixels = data[pos + 1:pos + 1 + 3 * width * height]
    corner = pixels[:3]
    hit = sum(1 for i in range(0, len(pixels), 3) if pixels[i:i + 3] != corner)
    return hit, width * height


def run_once(binary, scene, folder, timeout):
    """One run of the renderer: a dict of the outcome, the times and the --stats figures."""
    image = folder / "out.ppm"
    if image.exists():
        image.unlink()
    command = [str(binary), "-q", "--size", "16x16", "--stats", str(scene), "-o", str(image)]
    start = time.perf_counter()
    try:
        proc = subprocess.run(command, cwd=folder, stdout=subprocess.PIPE,
                              stderr=subprocess.PIPE, timeout=timeout)
    except subprocess.TimeoutExpired:
        return {"status": "timeout", "wall_s": time.perf_counter() - start,
                "message": f"no result after {timeout:g} s (killed)"}
    wall = time.perf_counter() - start
    stdout = proc.stdout.decode("utf-8", "replace")
    stderr = proc.stderr.decode("utf-8", "replace")
    result = {"rc": proc.returncode, "wall_s": wall,
              "read_s": stat_seconds(stdout, "read"), "build_s": stat_seconds(stdout, "build"),
              "render_s": stat_seconds(stdout, "render")}
    words = stat_words(stdout, "primitives")
    result["primitives"] = int(words[0]) if words and words[0].isdigit() else None
    words = stat_words(stdout, "peak memory")
    try:
        result["peak_mib"] = float(words[0]) if words else None
    except ValueError:
        result["peak_mib"] = None
    # The scene's folder is a temporary one: name the scene by its file name alone.
    first_err = next((line.strip() for line in stderr.splitlines() if line.strip()), "")
    first_err = first_err.replace(f"{folder}{os.sep}", "")
    if proc.returncode == 0:
        result["status"] = "ok"
        result["pixels_hit"], result["pixels"] = pixels_hit(image)
        if first_err:
            result["message"] = first_err[:300]
    elif proc.returncode < 0:
        result["status"] = "signal"
        result["message"] = f"killed by {signal_name(-proc.returncode)}" + (
            f": {first_err[:200]}" if first_err else "")
    else:
        result["status"] = "error"
        result["message"] = first_err[:300] or f"exit {proc.returncode}, nothing on stderr"
    return result


def median_of(runs):
    """The first run's outcome with each time replaced by the median over the runs."""
    summary = dict(runs[0])
    for key in ("wall_s", "read_s", "build_s", "render_s", "peak_mib"):
        values = [r[key] for r in runs if r.get(key) is not None]
        summary[key] = statistics.median(values) if values else None
    summary["repeats"] = len(runs)
    if len(runs) > 1:
        summary["walls_s"] = [r["wall_s"] for r in runs]
    return summary


def measure(args, name, n, folder):
    ext, writer = STRUCTURES[name]
    scene = folder / f"{name}_{n}{ext}"
    progress(f"{name} n={n}: writing {scene.name}")
    start = time.perf_counter()
    with open(scene, "w", encoding="ascii", buffering=1 << 20) as out:
        writer(out, n)
    generate_s = time.perf_counter() - start
    file_bytes = scene.stat().st_size
    runs = []
    for _ in range(args.repeat):
        result = run_once(args.bin, scene, folder, args.timeout)
        runs.append(result)
        if result["status"] != "ok":
            break
    summary = median_of(runs) if runs[-1]["status"] == "ok" else dict(runs[-1])
    summary.update({"n": n, "file_bytes": file_bytes, "generate_s": generate_s})
    if args.keep:
        summary["scene"] = str(scene)
    else:
        scene.unlink()
    progress(f"{name} n={n}: {summary['status']}, wall {summary['wall_s']:.3f} s"
             + (f", read {summary['read_s']:.4f} s" if summary.get("read_s") is not None else "")
             + (f", build {summary['build_s']:.4f} s" if summary.get("build_s") is not None
                else "")
             + (f": {summary['message']}" if summary.get("message") else ""))
    return summary


# ---------------------------------------------------------------------------------------------
# Analysis


def loglog_fit(points):
    """(slope, sizes) of the least-squares line of log t against log n over t > FIT_FLOOR_S."""
    used = [(n, t) for n, t in points if t is not None and t > FIT_FLOOR_S and n > 0]
    if len(used) < 2:
        return None, [n for n, _ in used]
    xs = [math.log(n) for n, _ in used]
    ys = [math.log(t) for _, t in used]
    mx, my = statistics.fmean(xs), statistics.fmean(ys)
    sxx = sum((x - mx) ** 2 for x in xs)
    if sxx == 0:
        return None, [n for n, _ in used]
    slope = sum((x - mx) * (y - my) for x, y in zip(xs, ys)) / sxx
    return slope, [n for n, _ in used]


def fits(entries):
    """Exponents of read, build and wall time (successful runs), and of the wall time of the
    runs refused with an error message (the error path), each with the sizes it used."""
    ok = [e for e in entries if e["status"] == "ok"]
    errors = [e for e in entries if e["status"] == "error"]
    result = {}
    for key, rows in (("read_s", ok), ("build_s", ok), ("wall_s", ok), ("error_wall_s", errors)):
        field = "wall_s" if key == "error_wall_s" else key
        slope, used = loglog_fit([(e["n"], e.get(field)) for e in rows])
        result[key] = {"exponent": slope, "sizes": used}
    return result


# ---------------------------------------------------------------------------------------------
# Report


def fmt_n(n):
    exponent = math.log10(n) if n > 0 else 0
    if abs(exponent - round(exponent)) < 1e-9:
        return f"10^{round(exponent)}"
    mantissa = n / 10 ** math.floor(exponent)
    if abs(mantissa - round(mantissa)) < 1e-9:
        return f"{round(mantissa)}e{math.floor(exponent)}"
    return str(n)


def fmt_s(v):
    if v is None:
        return "–"
    if v >= 10:
        return f"{v:.1f}"
    if v >= 1:
        return f"{v:.2f}"
    if v >= 0.01:
        return f"{v:.3f}"
    return f"{v:.4f}"


def fmt_exp(fit):
    if fit["exponent"] is None:
        return "–"
    return f"{fit['exponent']:.2f}"


def fmt_sizes(fit):
    return ", ".join(fmt_n(n) for n in fit["sizes"]) if fit["sizes"] else "none"


def fmt_bytes(b):
    return f"{b / 2**20:.1f} MiB" if b >= 2**20 else f"{b / 1024:.0f} KiB"


def cell(entry):
    """A summary-table cell: wall time, or what went wrong."""
    if entry is None:
        return ""
    status = entry["status"]
    if status == "ok":
        return (f"{fmt_s(entry['wall_s'])} (r {fmt_s(entry.get('read_s'))}, "
                f"b {fmt_s(entry.get('build_s'))})")
    if status == "timeout":
        return "timeout"
    if status == "skipped":
        return "skipped"
    if status == "signal":
        return entry["message"].split(":")[0]
    return f"error ({fmt_s(entry['wall_s'])})"


def escape(text, limit=160):
    if len(text) > limit:
        text = text[:limit - 1] + "…"
    return text.replace("|", "\\|").replace("\n", " ")


def markdown(report):
    sizes = report["sizes"]
    lines = [
        "# sfftrace input scaling",
        "",
        f"Binary `{report['bin']}`; {report['date']}, {report['machine']}; "
        f"`{report['command']}`.",
        "",
        f"Each scene holds one structure of n elements and is rendered at 16x16 "
        f"(`-q --size 16x16 --stats`), {report['repeat']} run(s) per size (median). "
        f"Times in seconds: wall = the whole process; read and build = its --stats lines. "
        f"Exponent: least-squares slope of log(time) against log(n) over the sizes whose time "
        f"is above {FIT_FLOOR_S * 1000:g} ms (listed). Timeout: {report['timeout']:g} s, "
        f"after which the larger sizes are skipped.",
        "",
        "## Summary: wall time (read, build) per size, and exponents",
        "",
        "| structure | " + " | ".join(f"n = {fmt_n(n)}" for n in sizes)
        + " | read exp. | read fit sizes | build exp. | wall exp. | wall fit sizes |",
        "| --- | " + " | ".join("---:" for _ in sizes) + " | ---: | --- | ---: | ---: | --- |",
    ]
    for s in report["structures"]:
        by_n = {e["n"]: e for e in s["entries"]}
        f = s["fits"]
        wall = f["wall_s"]
        wall_exp, wall_sizes = fmt_exp(wall), fmt_sizes(wall)
        if wall["exponent"] is None and f["error_wall_s"]["exponent"] is not None:
            wall_exp = fmt_exp(f["error_wall_s"]) + " (error path)"
            wall_sizes = fmt_sizes(f["error_wall_s"])
        lines.append(
            f"| {s['name']} | " + " | ".join(cell(by_n.get(n)) for n in sizes)
            + f" | {fmt_exp(f['read_s'])} | {fmt_sizes(f['read_s'])} | {fmt_exp(f['build_s'])}"
            + f" | {wall_exp} | {wall_sizes} |")
    lines += [
        "",
        "## Every run",
        "",
        "| structure | n | file | read s | build s | render s | wall s | peak MiB | primitives "
        "| pixels hit | outcome |",
        "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | --- |",
    ]
    for s in report["structures"]:
        for e in s["entries"]:
            if e["status"] == "skipped":
                lines.append(f"| {s['name']} | {fmt_n(e['n'])} | | | | | | | | | "
                             f"{escape(e['message'])} |")
                continue
            hit = ("" if e.get("pixels_hit") is None
                   else f"{e['pixels_hit']}/{e['pixels']}")
            outcome = e["status"] + (f": {escape(e['message'])}" if e.get("message") else "")
            peak = "–" if e.get("peak_mib") is None else f"{e['peak_mib']:.1f}"
            prims = "–" if e.get("primitives") is None else str(e["primitives"])
            lines.append(
                f"| {s['name']} | {fmt_n(e['n'])} | {fmt_bytes(e['file_bytes'])} | "
                f"{fmt_s(e.get('read_s'))} | {fmt_s(e.get('build_s'))} | "
                f"{fmt_s(e.get('render_s'))} | {fmt_s(e['wall_s'])} | {peak} | {prims} | "
                f"{hit} | {outcome} |")
    err = [s for s in report["structures"] if s["fits"]["error_wall_s"]["exponent"] is not None
           and s["fits"]["wall_s"]["exponent"] is not None]
    if err:
        lines += ["", "Wall-time exponents of the runs refused with an error (the error path):"]
        for s in err:
            f = s["fits"]["error_wall_s"]
            lines.append(f"- {s['name']}: {fmt_exp(f)} over {fmt_sizes(f)}")
    lines += ["", f"Total: {report['elapsed_s']:.0f} s; 1-minute load average "
              f"{report['load_start']:.2f} at the start, {report['load_end']:.2f} at the end "
              f"({os.cpu_count()} cores: a load above that means the times are inflated by "
              f"other work).", ""]
    return "\n".join(lines)


# ---------------------------------------------------------------------------------------------


def size_arg(text):
    try:
        value = int(float(text))
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text}")
    if value < 4:
        raise argparse.ArgumentTypeError("sizes must be at least 4")
    return value


def structures_arg(text):
    names = [name.strip() for name in text.split(",") if name.strip()]
    unknown = [name for name in names if name not in STRUCTURES]
    if unknown:
        raise argparse.ArgumentTypeError(
            f"unknown structure(s) {', '.join(unknown)}; known: {', '.join(STRUCTURES)}")
    return names


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter,
                                     epilog="\n\n".join(__doc__.split("\n\n")[1:]))
    parser.add_argument("--bin", default=str(REPO / "build" / "sfftrace"),
                        help="the sfftrace binary (default build/sfftrace)")
    parser.add_argument("--structures", type=structures_arg, default=list(STRUCTURES),
                        help="comma-separated structures (default: all): "
                             + ", ".join(STRUCTURES))
    parser.add_argument("--sizes", nargs="+", type=size_arg,
                        help="explicit sizes n (1e5 is accepted; default 1e3 1e4 1e5 1e6)")
    parser.add_argument("--max", type=size_arg, default=1000000,
                        help="largest n (default 1e6)")
    parser.add_argument("--repeat", type=int, default=1,
                        help="runs per size, the median is reported (default 1)")
    parser.add_argument("--timeout", type=float, default=120.0,
                        help="seconds a run may take; past it the run is killed and the larger "
                             "sizes of that structure are skipped (default 120)")
    parser.add_argument("--json", type=Path, metavar="FILE", help="also write the results as JSON")
    parser.add_argument("--work-dir", type=Path,
                        help="where scenes and images go (default: a temporary folder, removed "
                             "at the end)")
    parser.add_argument("--keep", action="store_true",
                        help="keep the generated scenes (and the work folder)")
    args = parser.parse_args()

    binary = Path(args.bin)
    if not binary.is_file() or not os.access(binary, os.X_OK):
        parser.error(f"{binary} is not an executable file (build it, or give --bin)")
    args.bin = binary.resolve()
    if args.repeat < 1:
        parser.error("--repeat must be at least 1")
    sizes = sorted(set(args.sizes or SIZES))
    sizes = [n for n in sizes if n <= args.max]
    if not sizes:
        parser.error("no size is at most --max")

    if args.work_dir:
        args.work_dir.mkdir(parents=True, exist_ok=True)
        folder = Path(tempfile.mkdtemp(prefix="input_scaling_", dir=args.work_dir))
    else:
        folder = Path(tempfile.mkdtemp(prefix="sfftrace_input_scaling_"))
    report = {
        "bin": str(args.bin),
        "command": shlex.join([Path(sys.executable).name, *sys.argv]),
        "date": datetime.datetime.now().isoformat(timespec="seconds"),
        "machine": f"{platform.node()}, {os.cpu_count()} cores",
        "load_start": os.getloadavg()[0],
        "sizes": sizes, "repeat": args.repeat, "timeout": args.timeout,
        "fit_floor_s": FIT_FLOOR_S, "structures": [],
    }
    started = time.perf_counter()
    try:
        for name in args.structures:
            entries = []
            stopped = None
            for n in sizes:
                if stopped is not None:
                    entries.append({"n": n, "status": "skipped",
                                    "message": f"skipped: timeout at n = {fmt_n(stopped)}"})
                    continue
                entry = measure(args, name, n, folder)
                entries.append(entry)
                if entry["status"] == "timeout":
                    stopped = n
            report["structures"].append({"name": name, "entries": entries,
                                         "fits": fits(entries)})
    except KeyboardInterrupt:
        report["interrupted"] = True
        progress("interrupted: reporting what was measured")
    finally:
        if not args.keep:
            shutil.rmtree(folder, ignore_errors=True)
        else:
            progress(f"scenes kept in {folder}")
    report["elapsed_s"] = time.perf_counter() - started
    report["load_end"] = os.getloadavg()[0]
    text = markdown(report)
    sys.stdout.write(text)
    sys.stdout.flush()
    if args.json:
        args.json.write_text(json.dumps(report, indent=1) + "\n")
        progress(f"wrote {args.json}")


if __name__ == "__main__":
    main()
