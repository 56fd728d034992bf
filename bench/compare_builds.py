#!/usr/bin/env python3
"""Two builds of sfftrace side by side: the same pictures, and their speed in paired runs.

    bench/compare_builds.py --before /work/build-before/sfftrace --after build/sfftrace
    bench/compare_builds.py --before OLD --after NEW --no-pictures --pairs 10 --max-other-load 0.3

Pictures: every row of every ../shared/reference/**/MANIFEST.tsv (its scene with its rtrace
option words; the SCN file too where the manifest names one) and every bundled scene
(scenes/*.sff, 128x128) is rendered by both builds as PPM, and the files must be the same bytes.
With --tiles N the after build also renders each picture as N tiles (--tile I/N, EXR, with one
and two threads in turn), which `sfftrace merge` must put together into the before build's
very bytes. Every difference is listed; the exit status is 1 if there is one.

Speed: the SPD default scenes (../shared/spd/default) at --size (1024), --threads (2), --pairs
times, each pair running the two builds back to back in alternating order. The wall time is
taken around the whole process; per scene the median of the after/before ratios of the pairs is
reported with how many pairs had the after build faster, and the geometric mean over scenes.
"""

import argparse
import math
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
SHARED = REPO.parent / "shared"
sys.path.insert(0, str(REPO / "bench"))
from run_bench import add_max_other_load_argument, wait_for_quiet  # noqa: E402


def manifest_rows(only):
    """(label, folder, scene file, option words) for every manifest row and bundled scene."""
    for manifest in sorted((SHARED / "reference").rglob("MANIFEST.tsv")):
        lines = [line.rstrip("\n").split("\t") for line in manifest.read_text().splitlines()]
        column = {name: i for i, name in enumerate(lines[0])}
        parts = manifest.parent.parts
        root = Path(*parts[:len(parts) - 1 - parts[::-1].index("reference")])
        for row in lines[1:]:
            png = row[column["png"]]
            if png in ("", "-"):
                continue
            words = row[column["options"]].split()
            for scene_column in ("scene", "scn"):
                if scene_column not in column:
                    continue
                scene = root / row[column[scene_column]]
                label = f"{manifest.parent.name}/{png} ({scene.suffix[1:]})"
                if re.search(only, label):
                    yield label, scene.parent, scene.name, words
    for scene in sorted((REPO / "scenes").glob("*.sff")):
        label = f"bundled/{scene.name}"
        if re.search(only, label):
            yield label, scene.parent, scene.name, ["w128", "h128"]


def render(binary, folder, scene, words, output, extra=()):
    """Renders with rtrace's words (as refcheck.py does); the error text, or None."""
    command = [binary, *words, *extra, "O1", scene, str(output)]
    try:
        p = subprocess.run(command, cwd=folder, capture_output=True, text=True, timeout=300)
    except subprocess.TimeoutExpired:
        return "timed out"
    if p.returncode != 0 or not output.exists():
        lines = (p.stderr or p.stdout).strip().splitlines()
        return f"exit {p.returncode}: {lines[-1] if lines else ''}"
    return None


def compare_pictures(args, work):
    differences = 0
    count = 0
    for label, folder, scene, words in manifest_rows(args.only):
        count += 1
        before, after = work / "before.ppm", work / "after.ppm"
        for f in (before, after):
            f.unlink(missing_ok=True)
        errors = [render(args.before, folder, scene, words, before),
                  render(args.after, folder, scene, words, after)]
        if errors[0] or errors[1]:
            if errors[0] != errors[1]:  # a scene both builds refuse alike is no difference
                print(f"{label}: before {errors[0] or 'rendered'}, after {errors[1] or 'rendered'}")
                differences += 1
            continue
        if before.read_bytes() != after.read_bytes():
            print(f"{label}: the pictures differ")
            differences += 1
            continue
        if args.tiles > 1:
            tiles = [work / f"tile{i}.exr" for i in range(args.tiles)]
            for i, tile in enumerate(tiles):
                tile.unlink(missing_ok=True)
                error = render(args.after, folder, scene, words, tile,
                               ["--tile", f"{i}/{args.tiles}", "--threads", str(1 + i % 2)])
                if error:
                    print(f"{label}: tile {i}/{args.tiles}: {error}")
                    differences += 1
                    break
            else:
                merged = work / "merged.ppm"
                p = subprocess.run([args.after, "merge", "-o", str(merged), *map(str, tiles)],
                                   capture_output=True, text=True)
                if p.returncode != 0 or merged.read_bytes() != before.read_bytes():
                    print(f"{label}: {args.tiles} tiles merged differ {p.stderr.strip()}")
                    differences += 1
    print(f"pictures: {count - differences}/{count} the same"
          + (f" (and as {args.tiles} tiles)" if args.tiles > 1 else ""))
    return differences


def timed(binary, scene, args, output):
    if args.max_other_load is not None:
        wait_for_quiet(args.max_other_load)
    start = time.perf_counter()
    subprocess.run([binary, "-q", "--size", f"{args.size}x{args.size}", "--threads",
                    str(args.threads), scene.name, "-o", str(output)], cwd=scene.parent,
                   check=True, capture_output=True)
    return time.perf_counter() - start


def compare_speed(args, work):
    scenes = sorted((SHARED / "spd" / "default").glob("*.sff"))
    ratios = {}
    rows = []
    for scene in scenes:
        pairs = []
        for k in range(args.pairs):
            order = (args.before, args.after) if k % 2 == 0 else (args.after, args.before)
            times = {b: timed(b, scene, args, work / "speed.ppm") for b in order}
            pairs.append((times[args.before], times[args.after]))
        ratio = statistics.median(a / b for b, a in pairs)
        faster = sum(a < b for b, a in pairs)
        ratios[scene.stem] = ratio
        rows.append(f"| {scene.stem} | {statistics.median(b for b, _ in pairs) * 1000:.1f} | "
                    f"{statistics.median(a for _, a in pairs) * 1000:.1f} | {ratio:.3f} | "
                    f"{faster}/{len(pairs)} |")
    print(f"\n{args.size}x{args.size}, {args.threads} threads, {args.pairs} interleaved pairs:\n")
    print("| scene | before ms | after ms | after/before (median of pairs) | after faster |")
    print("| --- | --- | --- | --- | --- |")
    print("\n".join(rows))
    mean = math.exp(statistics.mean(math.log(r) for r in ratios.values()))
    print(f"| geometric mean | | | {mean:.3f} | |")


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--before", required=True, help="the old build's sfftrace")
    parser.add_argument("--after", required=True, help="the new build's sfftrace")
    parser.add_argument("--only", default=".", help="regex on the picture labels")
    parser.add_argument("--tiles", type=int, default=0, help="also merge N tiles (after build)")
    parser.add_argument("--no-pictures", action="store_true")
    parser.add_argument("--pairs", type=int, default=0, help="timed pairs per SPD scene")
    parser.add_argument("--size", type=int, default=1024)
    parser.add_argument("--threads", type=int, default=2)
    add_max_other_load_argument(parser)
    args = parser.parse_args()
    args.before, args.after = os.path.abspath(args.before), os.path.abspath(args.after)
    with tempfile.TemporaryDirectory(prefix="compare-builds-") as tmp:
        work = Path(tmp)
        differences = 0 if args.no_pictures else compare_pictures(args, work)
        if args.pairs:
            compare_speed(args, work)
    return 1 if differences else 0


if __name__ == "__main__":
    sys.exit(main())
