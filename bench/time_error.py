#!/usr/bin/env python3
"""Time against error: sfftrace's and rtrace's settings, wall time against RMSE to a converged image.

    bench/time_error.py --rtrace /work/ref/bin/rtrace            # every scene, 256x256
    bench/time_error.py --rtrace /work/ref/bin/rtrace --scenes logo,demo --size 512 --repeat 5

For every scene a converged reference is rendered once by sfftrace (REF below: 8 times the
image size, adaptive supersampling to 3 levels with a tiny threshold, jittered, then averaged
down block by block; cached in OUT_DIR/refs) and checked against a second one made the same
way at another scale with another seed (CHECK).  Then every setting of both renderers is
run, interleaved and --repeat times (the median wall time is kept): sampling levels 0..3 in
the adaptive, semi-adaptive and fixed modes (sfftrace --samples/--antialias, rtrace pN aN),
the aliasing threshold at the highest level (--alias-threshold, A), supersampling rays that
test every object (i1), the sample counts of extended and planar lights (scene data for
both renderers, so written into copies of the scene), and sfftrace's patch tessellation
rates against the exact patch (--patches; rtrace has only the exact patch).

Error: the RMSE over all pixels and all three channels, in linear 0..1 units (8-bit level /
255), of the renderer's 8-bit picture against the converged image quantized to 8 bits by
the rule both renderers use (round(256 v), clamped to 0..255; no gamma).  A perfect
renderer therefore scores 0.  The RMSE against the unquantized float image is kept too.

Time: wall-clock seconds of the whole process (time.perf_counter around it), which is what a
user waits for.  Each round also times the bare process start of each renderer
(`sfftrace --version`, `rtrace` with no arguments).  The second panel of every plot shows
the time inside the renderer: sfftrace's own phase times (--stats: read, build, render,
write), rtrace's wall time less its start.

Output: one PNG per scene (log-log, both renderers on the same axes) into --plots, Markdown
tables into --markdown, everything measured into --json (written after every scene);
--replot JSON redraws plots and tables without running anything.  Needs numpy and
matplotlib (Debian: apt-get install -y python3-matplotlib, used through /usr/bin/python3);
EXR references are read through OpenImageIO's Python module when present
(python3-openimageio), else through oiiotool.
"""

import argparse
import hashlib
import json
import math
import os
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
REPO = HERE.parent
SHARED = REPO.parent / "shared"
SYSTEM_PYTHON = "/usr/bin/python3"


def require_plot_modules():
    """numpy and matplotlib, or a clear message (re-running under Debian's python3 if it has them)."""
    try:
        import numpy  # noqa: F401
        import matplotlib  # noqa: F401
        return
    except ImportError as error:
        missing = error.name
    if os.path.realpath(sys.executable) != os.path.realpath(SYSTEM_PYTHON) \
            and os.path.exists(SYSTEM_PYTHON) and not os.environ.get("TIME_ERROR_REEXEC"):
        probe = subprocess.run([SYSTEM_PYTHON, "-c", "import numpy, matplotlib"],
                               capture_output=True, check=False)
        if probe.returncode == 0:
            print(f"time_error.py: {missing} is not importable by {sys.executable}; "
                  f"running under {SYSTEM_PYTHON}, which has it", file=sys.stderr)
            os.environ["TIME_ERROR_REEXEC"] = "1"
            os.execv(SYSTEM_PYTHON, [SYSTEM_PYTHON, *sys.argv])
    sys.exit(f"time_error.py: the Python module '{missing}' is missing.\n"
             "  It needs numpy and matplotlib; on Debian: apt-get install -y python3-matplotlib\n"
             f"  (then run the script with {SYSTEM_PYTHON}, which sees Debian's packages).")


require_plot_modules()
import numpy as np  # noqa: E402

sys.dont_write_bytecode = True  # no __pycache__ in bench/
sys.path.insert(0, str(HERE))
from run_bench import (add_max_other_load_argument, machine_info, renderer_file,  # noqa: E402
                       resolve_tools, rtrace_limit_words, run_timed, sfftrace_peak_mib,
                       wait_for_quiet)

try:
    import OpenImageIO as oiio  # noqa: E402
except ImportError:
    oiio = None


# ---------------------------------------------------------------------------------------
# Scenes and the settings measured on them

MODES = {  # sfftrace --antialias word -> rtrace a word
    "adaptive": "a0", "semi": "a1", "fixed": "a2"}
THRESHOLDS = (0.1, 0.05, 0.02, 0.01)  # A at the highest level, adaptive; 0.05 is the default
# sfftrace's defaults for long-option use, named where an rtrace word is also given (any rtrace
# word switches sfftrace to rtrace's defaults: textures off, --compat rtrace).
SFFTRACE_DEFAULTS = ["--textures", "auto", "--compat", "fixed"]


# The converged image: rendered at `scale` times the size, adaptive supersampling to 3 levels
# with a small threshold (every edge, texture detail and penumbra is split to 1/8 of the
# sub-pixel), jittered, supersampling rays testing all objects (i1), then averaged down
# scale x scale. The check is made the same way at another scale with another seed.
REF = dict(scale=8, samples=3, threshold=0.005, seed=1)
CHECK = dict(scale=6, samples=3, threshold=0.005, seed=2)


def scene_table():
    """name -> scene description: its file, the words it needs, its curves, its reference."""
    features = SHARED / "scenes" / "features"
    return {
        # sfftrace's default --textures auto reads demo's Textures section and the patch
        # scene's inline texture: its pictures are those of --textures section / inline.
        "demo": dict(path=SHARED / "scenes" / "demo.sff", rtrace=["t2"],
                     sfftrace=[], curves=["sampling", "threshold", "i1"],
                     reference=REF, check=CHECK),
        "logo": dict(path=REPO / "scenes" / "logo.sff", rtrace=[], sfftrace=[],
                     curves=["sampling", "threshold", "i1"],
                     reference=REF, check=CHECK),
        "balls": dict(path=SHARED / "spd" / "2" / "balls.sff", rtrace=[], sfftrace=[],
                      curves=["sampling", "threshold", "i1"],
                      reference=REF, check=CHECK),
        "teapot": dict(path=SHARED / "spd" / "2" / "teapot.sff", rtrace=[], sfftrace=[],
                       curves=["sampling", "threshold", "i1"],
                       reference=REF, check=CHECK),
        # The scene's own light has 32 samples (the reference's); its sampling curves use 8
        # (a tenth of the cost). The screen-size rule allows up to 40 at 256x256. Two samples
        # give an empty grid (2x2 less its 4 corners): the light vanishes in both renderers.
        "extended": dict(path=features / "feat_light_extended.sff", rtrace=[], sfftrace=[],
                         curves=["sampling", "i1", "light"], light_counts=(3, 4, 8, 16, 32),
                         sampling_light=8,
                         reference=dict(REF, scale=4), check=dict(CHECK, scale=3)),
        "planar": dict(path=features / "feat_light_planar.sff", rtrace=[], sfftrace=[],
                       curves=["light"], light_counts=(3, 4, 8, 16, 32),
                       reference=dict(REF, scale=2), check=dict(CHECK, scale=1)),
        "patch": dict(path=SHARED / "scenes" / "own_patchtest.sff", rtrace=["t1"],
                      sfftrace=[], curves=["sampling", "i1", "patches"],
                      patch_rates=(1, 2, 4, 8, 16, 32),
                      reference=REF, check=CHECK),
    }


DEFAULT_SCENES = ("demo", "logo", "balls", "teapot", "extended", "patch")


def make_points(scene):
    """Every (renderer, setting) to run on a scene, with the curves each belongs to.

    A point: key, renderer, setting (the same text for the two renderers' equivalent
    settings; the tables pair them by it), args, variant (light sample count written into
    the scene, or None) and curves (name -> order on the curve and the label drawn beside
    the marker). Points that several curves share (p0 of every mode) are run once.
    """
    points = {}
    sampling_light = scene.get("sampling_light")

    def add(renderer, key, label, args, curve, order, setting, variant=sampling_light):
        if variant is not None:
            setting += f", light N{variant}"
        p = points.setdefault(key, dict(key=key, renderer=renderer, setting=setting, args=args,
                                        variant=variant, curves={}))
        p["curves"][curve] = {"order": order, "label": label}

    def both(key, label, sff_args, rt_args, curve, order, setting, variant=sampling_light):
        add("sfftrace", "s-" + key, label, sff_args, f"sfftrace {curve[0]}", order, setting,
            variant)
        add("rtrace", "r-" + key, label, rt_args, f"rtrace {curve[1]}", order, setting, variant)

    def sampling(level, mode):
        return ["--samples", str(level)] + (["--antialias", mode] if level else [])

    if "sampling" in scene["curves"]:
        for mode, word in MODES.items():
            for level in (0, 1, 2, 3):
                key = f"p{level}" + (f"-{mode}" if level else "")
                both(key, f"p{level}", sampling(level, mode),
                     [f"p{level}"] + ([word] if level else []), (mode, word), level,
                     f"p{level} {mode} ({word})" if level else "p0")
    if "threshold" in scene["curves"]:
        for order, a in enumerate(THRESHOLDS):
            default = a == 0.05
            # sfftrace 0.1.0 handles --alias-threshold as the rtrace word A, which also turns
            # its defaults into rtrace's (no textures, --compat rtrace): its own defaults are
            # restored here by name.
            both("p3-adaptive" + ("" if default else f"-A{a}"), f"A{a}",
                 sampling(3, "adaptive") +
                 ([] if default else ["--alias-threshold", str(a)] + SFFTRACE_DEFAULTS),
                 ["p3", "a0"] + ([] if default else [f"A{a}"]),
                 ("p3 adaptive, A", "p3 a0, A"), order,
                 "p3 adaptive (a0)" + ("" if default else f", A {a}"))
    if "i1" in scene["curves"]:
        # Supersampling rays that test every object (i1), not only those seen at the
        # pixel's corners; sfftrace has no long option for it.
        for level in (0, 1, 2, 3):
            both(f"p{level}" + ("-adaptive-i1" if level else ""), f"p{level}",
                 sampling(level, "adaptive") + ([*SFFTRACE_DEFAULTS, "i1"] if level else []),
                 [f"p{level}"] + (["a0", "i1"] if level else []),
                 ("adaptive, i1", "a0 i1"), level,
                 f"p{level} adaptive (a0), i1" if level else "p0")
    if "light" in scene["curves"]:
        # Extended/planar light sample counts (scene data, the same file for both), at p0
        # and at p3 adaptive.
        for level in (0, 3):
            for order, n in enumerate(scene["light_counts"]):
                tag = "" if n == sampling_light and "sampling" in scene["curves"] else f"-L{n}"
                both(("p0" if level == 0 else "p3-adaptive") + tag, f"N{n}",
                     sampling(level, "adaptive"), ["p0"] if level == 0 else ["p3", "a0"],
                     (f"light samples, p{level}" + (" adaptive" if level else ""),
                      f"light samples, p{level}" + (" a0" if level else "")), order,
                     "p0" if level == 0 else "p3 adaptive (a0)", n)
    if "patches" in scene["curves"]:
        # Tessellation rates against the exact patch, at p0 and at the highest level of the
        # adaptive and of the fixed mode (where the pixel error no longer hides the
        # tessellation's).
        for level, mode in ((0, "adaptive"), (3, "adaptive"), (3, "fixed")):
            base = sampling(level, mode)
            name = f"p{level} {mode}" if level else "p0"
            key = f"p{level}-{mode}" if level else "p0"
            curve = f"sfftrace patches, {name}"
            add("sfftrace", "s-" + key, "exact", base, curve, 99,
                f"{name} ({MODES[mode]})" if level else "p0")
            for order, rate in enumerate(scene["patch_rates"]):
                add("sfftrace", f"s-{key}-T{rate}", f"T{rate}",
                    base + ["--patches", f"tessellate={rate}"], curve, order,
                    f"{name}, tessellate={rate}")
            add("sfftrace", f"s-{key}-Tauto", "auto", base + ["--patches", "auto"], curve, 50,
                f"{name}, patches auto")
    return list(points.values())


# ---------------------------------------------------------------------------------------
# Scene variants: the light sample counts are scene data

def read_view(path):
    """Eye, look and the two half angles from an SFF file's first lines."""
    lines = Path(path).read_text(encoding="latin-1").splitlines()
    nums = [[float(t) for t in re.findall(r"[-+]?[\d.]+(?:[eE][-+]?\d+)?", line)[:3]]
            for line in lines[1:5]]
    return nums[0], nums[1], nums[3]


def light_rule_samples(path, size, light_size):
    """The most samples per side the reference's screen-size rule allows (sff.md, lights):
    trunc(a * size / pixel_distance), a = D / (D + size/4), D the gaze distance."""
    eye, look, half = read_view(path)
    gaze = math.dist(eye, look)
    tx, ty = (math.tan(math.radians(h)) for h in half)
    pixel = gaze * 2.0 / size * math.hypot(tx, ty)
    atten = gaze / (gaze + light_size * 0.25)
    return int(atten * light_size / pixel)


def light_sizes(path):
    """(line index, type, tokens) of every extended and planar light of an SFF scene."""
    lines = Path(path).read_text(encoding="latin-1").splitlines()
    start = next(i for i, line in enumerate(lines) if line.strip().lower() == "lights")
    found = []
    for i in range(start + 1, len(lines)):
        tokens = lines[i].split()
        if not tokens:
            break
        if tokens[0] in ("3", "4"):
            found.append((i, int(tokens[0]), tokens))
    return lines, found


def write_light_variant(path, count, size, out_dir, rule_cap):
    """A copy of the scene whose extended/planar lights take `count` samples per side
    (planar: the second side scaled as the scene has it); 'max': as many as the screen-size
    rule allows at this image size (and never fewer than the scene has). With rule_cap,
    counts are capped by the rule at `size`, so that renders at a multiple of the size keep
    the sample count of the target size."""
    lines, lights = light_sizes(path)
    if not lights:
        raise SystemExit(f"{path}: no extended or planar light to vary")
    chosen = []
    for i, kind, tokens in lights:
        if kind == 3:
            side = 2.0 * float(tokens[7])
            rule = light_rule_samples(path, size, side)
            n = {"max": rule + 1, "scene": int(tokens[8])}.get(count) or int(count)
            if rule_cap:
                n = min(n, rule + 1)
            tokens[8] = str(max(1, min(256, n)))
            chosen.append(tokens[8])
        else:
            v1 = math.hypot(*map(float, tokens[7:10]))
            v2 = math.hypot(*map(float, tokens[10:13]))
            rule = light_rule_samples(path, size, max(v1, v2))
            s1, s2 = int(tokens[13]), int(tokens[14])
            n1 = {"max": rule + 1, "scene": s1}.get(count) or int(count)
            if rule_cap:
                n1 = min(n1, rule + 1)
            n2 = 0 if s2 == 0 else max(2, round(n1 * s2 / s1))
            if rule_cap and n2:
                n2 = min(n2, rule + 1)
            tokens[13], tokens[14] = str(max(2, min(256, n1))), str(min(256, n2))
            chosen.append(f"{tokens[13]}x{tokens[14]}")
        lines[i] = " ".join(tokens)
    variant = out_dir / f"{Path(path).stem}_L{count}_{size}.sff"
    variant.write_text("\n".join(lines) + "\n", encoding="latin-1")
    return variant, ",".join(chosen)


# ---------------------------------------------------------------------------------------
# Images

def read_ppm(path):
    """An 8-bit binary PPM (P6) as a uint8 array (height, width, 3)."""
    data = Path(path).read_bytes()
    match = re.match(rb"P6\s+(\d+)\s+(\d+)\s+(\d+)\s", data)
    if not match or int(match.group(3)) != 255:
        raise ValueError(f"{path}: not an 8-bit binary PPM")
    w, h = int(match.group(1)), int(match.group(2))
    return np.frombuffer(data, np.uint8, w * h * 3, match.end()).reshape(h, w, 3)


def read_float_image(path):
    """A float image (EXR) as float64 (height, width, 3): OpenImageIO's Python module, or
    oiiotool's pixel dump when that is missing."""
    if oiio is not None:
        buf = oiio.ImageBuf(str(path))
        pixels = buf.get_pixels(oiio.FLOAT)
        if pixels is None or buf.has_error:
            raise RuntimeError(f"{path}: {buf.geterror()}")
        return np.asarray(pixels, np.float64)[:, :, :3]
    if not shutil.which("oiiotool"):
        raise SystemExit("reading EXR needs OpenImageIO's Python module "
                         "(apt-get install -y python3-openimageio) or oiiotool")
    # Every pixel: --dumpdata:empty=0 would leave out the black ones.
    dump = subprocess.run(["oiiotool", "--dumpdata", str(path)], capture_output=True,
                          text=True, check=True).stdout
    spec = re.search(r"(\d+)\s*x\s*(\d+)", dump)
    w, h = int(spec.group(1)), int(spec.group(2))
    values = [float(v) for line in dump.splitlines() if line.lstrip().startswith("Pixel")
              for v in line.split(":", 1)[1].split()]
    return np.array(values, np.float64).reshape(h, w, -1)[:, :, :3]


def quantize(image):
    """Both renderers' 8-bit rule: round(256 v) (halves away from zero), clamped to 0..255."""
    return np.clip(np.floor(256.0 * np.maximum(image, 0.0) + 0.5), 0, 255)


def rmse_bytes(a, b):
    """RMSE of two 8-bit pictures in 0..1 units (levels / 255), all pixels and channels."""
    d = (np.asarray(a, np.float64) - np.asarray(b, np.float64)) / 255.0
    return float(np.sqrt(np.mean(d * d)))


def rmse_float(picture, reference):
    """RMSE of an 8-bit picture (decoded as level / 256) against an unquantized float image."""
    d = np.asarray(picture, np.float64) / 256.0 - np.clip(reference, 0.0, 255.0 / 256.0)
    return float(np.sqrt(np.mean(d * d)))


def downsample(image, factor):
    h, w, c = image.shape
    return image.reshape(h // factor, factor, w // factor, factor, c).mean(axis=(1, 3))


# ---------------------------------------------------------------------------------------
# Running

def file_key(path):
    st = os.stat(path)
    return f"{st.st_size}-{int(st.st_mtime)}"


def render_reference(args, name, scene, settings, tag):
    """The converged image of a scene (float, size x size), see REF. Cached in OUT_DIR/refs."""
    size = args.size
    scale = settings["scale"]
    path = scene["path"]
    light_note = None
    if light_sizes(scene["path"])[1]:
        # Extended/planar lights: the largest count of the light curve where there is one,
        # the scene's own count otherwise; capped by the screen-size rule at the target size,
        # so the reference rendered at a multiple of the size keeps the target size's count.
        count = max(scene["light_counts"]) if "light" in scene["curves"] else "scene"
        path, light_note = write_light_variant(scene["path"], count, size, args.work, True)
    words = list(scene["sfftrace"])
    if "--textures" not in words:
        words += ["--textures", "auto"]
    command = [args.sfftrace, "-q", "--size", f"{size * scale}x{size * scale}", *words,
               "--compat", "fixed", "--samples", str(settings["samples"]),
               "--antialias", "adaptive", "--alias-threshold", str(settings["threshold"]),
               "--jitter", "--seed", str(settings["seed"]), "i1"]
    renderer = file_key(renderer_file(args.sfftrace))
    key = hashlib.sha1(json.dumps([Path(path).read_text(encoding="latin-1"), command[2:],
                                   renderer]).encode()).hexdigest()[:12]
    cache = args.out_dir / "refs" / f"{name}_{size}_{tag}_{key}.npy"
    meta_path = cache.with_suffix(".json")
    if cache.exists() and meta_path.exists():
        return np.load(cache), json.loads(meta_path.read_text())
    cache.parent.mkdir(parents=True, exist_ok=True)
    exr = args.work / f"{name}_{tag}.exr"
    command += [str(path), str(exr)]
    print(f"  {tag}: {' '.join(command[1:])}", file=sys.stderr, flush=True)
    result = run_timed(command, scene["path"].parent, args.work / f"{name}_{tag}.log")
    if result["rc"] != 0:
        sys.exit(f"{name}: the {tag} render failed (rc {result['rc']}): {result['log'][-600:]}")
    image = downsample(read_float_image(exr), scale)
    meta = dict(settings, command=[str(c) for c in command], seconds=result["wall_s"],
                cpu_s=result["user_s"] + result["sys_s"], light_samples=light_note)
    np.save(cache, image)
    meta_path.write_text(json.dumps(meta, indent=1) + "\n")
    exr.unlink()
    return image, meta


def command_for(args, scene, point, scene_path, image):
    size = args.size
    if point["renderer"] == "sfftrace":
        return [args.sfftrace, "--stats", "-q", "--size", f"{size}x{size}", *scene["sfftrace"],
                *point["args"], str(scene_path), str(image)]
    return [args.rtrace, f"w{size}", f"h{size}", "O1", *rtrace_limit_words(scene["path"]),
            *scene["rtrace"], *point["args"], str(scene_path), str(image)]


def measure_scene(args, name, scene):
    print(f"{name}: {scene['path']}", file=sys.stderr, flush=True)
    reference, ref_meta = render_reference(args, name, scene, scene["reference"], "reference")
    ref_bytes = quantize(reference)
    entry = {"scene": name, "path": str(scene["path"]), "size": args.size,
             "reference": ref_meta, "points": []}
    if not args.no_check:
        check, check_meta = render_reference(args, name, scene, scene["check"], "check")
        entry["check"] = dict(check_meta, rmse=rmse_bytes(quantize(check), ref_bytes),
                              rmse_float=float(np.sqrt(np.mean((check - reference) ** 2))))
        print(f"  reference check: RMSE {entry['check']['rmse']:.2e} "
              f"(float {entry['check']['rmse_float']:.2e})", file=sys.stderr, flush=True)

    points = [p for p in make_points(scene) if p["renderer"] == "sfftrace" or args.rtrace]
    for p in points:
        p["scene_path"], p["light_samples"] = scene["path"], None
        if p["variant"] is not None:
            p["scene_path"], p["light_samples"] = write_light_variant(
                scene["path"], p["variant"], args.size, args.work, False)
        p["image"] = args.work / f"{name}_{p['key']}.ppm"
        p["command"] = command_for(args, scene, p, p["scene_path"], p["image"])
        p["runs"] = []
    # Interleave: sfftrace and rtrace settings alternate within each round.
    sff = [p for p in points if p["renderer"] == "sfftrace"]
    rt = [p for p in points if p["renderer"] == "rtrace"]
    order = [p for pair in zip(sff, rt) for p in pair]
    order += sff[len(rt):] + rt[len(sff):]
    starts = {"sfftrace": [], "rtrace": []}
    start_cmds = {"sfftrace": [args.sfftrace, "--version"]}
    if args.rtrace:
        start_cmds["rtrace"] = [args.rtrace]
    for repeat in range(args.repeat):
        for renderer, command in start_cmds.items():
            starts[renderer].append(
                run_timed(command, args.work, args.work / "start.log")["wall_s"])
        for p in order:
            spent = sum(r["wall_s"] for r in p["runs"])
            if p["runs"] and spent > args.max_point_seconds:
                continue
            if args.max_other_load is not None:
                wait_for_quiet(args.max_other_load)
            own_peak = sfftrace_peak_mib if p["renderer"] == "sfftrace" else None
            result = run_timed(p["command"], scene["path"].parent, args.work / "run.log",
                               own_peak)
            if result["rc"] != 0:
                sys.exit(f"{name} {p['key']} failed (rc {result['rc']}): "
                         f"{' '.join(map(str, p['command']))}\n{result['log'][-600:]}")
            run = {k: result[k] for k in ("wall_s", "user_s", "sys_s", "peak_mib",
                                          "other_cores")}
            phases = {k: re.search(rf"^time {k}\s+([\d.]+)", result["log"], re.M)
                      for k in ("read", "build", "render", "write")}
            run["render_s"] = float(phases["render"].group(1)) if phases["render"] else None
            run["inside_s"] = sum(float(m.group(1)) for m in phases.values() if m) \
                if all(phases.values()) else None
            p["runs"].append(run)
            if len(p["runs"]) == 1:
                picture = read_ppm(p["image"])
                p["rmse"] = rmse_bytes(picture, ref_bytes)
                p["rmse_float"] = rmse_float(picture, reference)
        print(f"  round {repeat + 1}/{args.repeat} done", file=sys.stderr, flush=True)
    entry["start_s"] = {r: statistics.median(v) for r, v in starts.items() if v}
    for p in points:
        walls = [r["wall_s"] for r in p["runs"]]
        summary = {k: p[k] for k in ("key", "renderer", "setting", "args", "curves", "rmse",
                                     "rmse_float", "light_samples")}
        summary["command"] = [str(c) for c in p["command"]]
        summary["walls_s"] = walls
        summary["wall_s"] = statistics.median(walls)
        summary["cpu_s"] = statistics.median(r["user_s"] + r["sys_s"] for r in p["runs"])
        summary["other_cores"] = statistics.median(r["other_cores"] for r in p["runs"])
        renders = [r["render_s"] for r in p["runs"] if r["render_s"] is not None]
        summary["render_s"] = statistics.median(renders) if renders else None
        summary["less_start_s"] = max(summary["wall_s"] - entry["start_s"][p["renderer"]], 1e-4)
        # Time inside the renderer: sfftrace's own phase times (read, build, render, write);
        # rtrace, a static binary that starts in about a millisecond, its wall time less its
        # measured start.
        inside = [r["inside_s"] for r in p["runs"] if r.get("inside_s") is not None]
        summary["net_s"] = statistics.median(inside) if inside else summary["less_start_s"]
        entry["points"].append(summary)
    for p in points:
        p["image"].unlink(missing_ok=True)
    return entry


# ---------------------------------------------------------------------------------------
# Analysis

def curves_of(entry):
    """curve name -> its points in order, each with the label it has on that curve."""
    curves = {}
    for p in entry["points"]:
        for curve, place in p["curves"].items():
            curves.setdefault(curve, []).append((place["order"], dict(p, label=place["label"])))
    return {c: [p for _, p in sorted(v, key=lambda t: t[0])] for c, v in curves.items()}


def counterpart(rtrace_curve):
    """The sfftrace curve that does what an rtrace curve does."""
    for mode, word in MODES.items():
        if rtrace_curve == f"rtrace {word}":
            return f"sfftrace {mode}"
    return {"rtrace p3 a0, A": "sfftrace p3 adaptive, A",
            "rtrace a0 i1": "sfftrace adaptive, i1",
            "rtrace light samples, p0": "sfftrace light samples, p0",
            "rtrace light samples, p3 a0": "sfftrace light samples, p3 adaptive",
            }.get(rtrace_curve)


def best_within(points, seconds, key):
    """The lowest error of the points that take at most `seconds` (None if none is as fast)."""
    fit = [p for p in points if p[key] <= seconds]
    return min(fit, key=lambda p: p["rmse"]) if fit else None


def verdict(sfftrace_point, rtrace_point):
    """'lower', 'equal' (within 3 %: in practice the same setting, faster; the two renderers'
    random numbers for jitter and area lights differ) or 'higher'; 'slower' when sfftrace
    has no setting that takes no more time."""
    if sfftrace_point is None:
        return "slower"
    ratio = sfftrace_point["rmse"] / max(rtrace_point["rmse"], 1e-12)
    return "lower" if ratio < 0.97 else "equal" if ratio <= 1.03 else "higher"


def equal_time(entry, key):
    """For every rtrace point: sfftrace's best error in no more time, on the same curve and
    over every sfftrace setting. key: 'wall_s' or 'net_s'."""
    curves = curves_of(entry)
    sff_all = [p for p in entry["points"] if p["renderer"] == "sfftrace"]
    rows = []
    for curve, pts in curves.items():
        if not curve.startswith("rtrace"):
            continue
        same = curves.get(counterpart(curve), [])
        for p in pts:
            s_same = best_within(same, p[key], key)
            s_any = best_within(sff_all, p[key], key)
            rows.append(dict(curve=curve, label=p["label"], key=p["key"], setting=p["setting"],
                             time=p[key], rmse=p["rmse"],
                             same=s_same, any=s_any, same_is=verdict(s_same, p),
                             any_is=verdict(s_any, p)))
    return rows


# ---------------------------------------------------------------------------------------
# Plots and tables

COLOURS = {"adaptive": "tab:blue", "semi": "tab:orange", "fixed": "tab:green",
           "a0": "tab:blue", "a1": "tab:orange", "a2": "tab:green", "A": "tab:purple",
           "light": "tab:red", "patches": "tab:brown"}


def colour(curve):
    if curve.endswith(", A"):
        return COLOURS["A"]
    if curve.endswith("i1"):
        return "tab:cyan"
    if curve.startswith("sfftrace patches, p3 adaptive"):
        return "tab:olive"
    if curve.startswith("sfftrace patches, p3 fixed"):
        return "tab:pink"
    if "light" in curve:
        return COLOURS["light"] if "p0" in curve else "tab:brown"
    if "patches" in curve:
        return COLOURS["patches"]
    return COLOURS.get(curve.split()[-1], "black")


def plot_scene(entry, path, machine):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    curves = curves_of(entry)
    fig, axes = plt.subplots(1, 2, figsize=(13, 5.6), sharey=True)
    titles = {"wall_s": "wall time of the whole process (s)",
              "net_s": "time inside the renderer (s): sfftrace's read+build+render+write,\n"
                       "rtrace's wall time less its start"}
    for ax, key in zip(axes, ("wall_s", "net_s")):
        for curve, pts in sorted(curves.items()):
            sff = curve.startswith("sfftrace")
            xs = [p[key] for p in pts]
            ys = [max(p["rmse"], 1e-5) for p in pts]
            ax.plot(xs, ys, "-" if sff else "--", marker="o" if sff else "s",
                    color=colour(curve), mfc=colour(curve) if sff else "white",
                    label=curve, lw=1.4, ms=5)
            for x, y, p in zip(xs, ys, pts):
                ax.annotate(p["label"], (x, y), textcoords="offset points",
                            xytext=(4, 3 if sff else -9), fontsize=6.5, color=colour(curve))
        check = entry.get("check")
        if check:
            ax.axhline(max(check["rmse"], 1e-5), color="grey", ls=":", lw=1)
            ax.annotate("reference check", (ax.get_xlim()[0], check["rmse"]),
                        textcoords="offset points", xytext=(2, 2), fontsize=7, color="grey")
        if key == "wall_s":
            for renderer, seconds in entry.get("start_s", {}).items():
                ax.axvline(seconds, color="grey", ls="-." if renderer == "rtrace" else "--",
                           lw=0.8)
                ax.annotate(f"{renderer} start", (seconds, ax.get_ylim()[0]), rotation=90,
                            textcoords="offset points", xytext=(2, 4), fontsize=7,
                            color="grey")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel(titles[key])
        ax.grid(True, which="both", alpha=0.25)
    axes[0].set_ylabel("RMSE to the converged image (8-bit, 0..1)")
    axes[1].legend(fontsize=7, loc="upper right")
    fig.suptitle(f"{entry['scene']} ({Path(entry['path']).name}), {entry['size']}x{entry['size']}: "
                 f"solid = sfftrace (all cores), dashed = rtrace; {machine}", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def fmt_s(v):
    return "–" if v is None else (f"{v:.3f}" if v < 10 else f"{v:.1f}")


def fmt_e(v):
    return "–" if v is None else f"{v:.2e}"


def scene_tables(entry):
    lines = [f"### {entry['scene']} ({entry['path']}, {entry['size']}x{entry['size']})", ""]
    ref = entry["reference"]
    words = " ".join(ref["command"][1:-2])
    lines.append(f"Reference: `sfftrace {words}`, averaged {ref['scale']}x{ref['scale']} "
                 f"({ref['seconds']:.0f} s wall, {ref['cpu_s']:.0f} s CPU)"
                 + (f"; light samples {ref['light_samples']}" if ref.get("light_samples") else "")
                 + ".")
    if entry.get("check"):
        c = entry["check"]
        lines.append(f"Check: the same at {c['scale']}x with seed {c['seed']}: RMSE "
                     f"{c['rmse']:.1e} (float {c['rmse_float']:.1e}) against the reference; the "
                     f"smallest error measured is {min(p['rmse'] for p in entry['points']):.1e} "
                     f"(float {min(p['rmse_float'] for p in entry['points']):.1e}).")
    s = entry.get("start_s", {})
    load = statistics.median(p["other_cores"] for p in entry["points"])
    lines.append("Process start-up (median wall): " +
                 ", ".join(f"{r} {v:.3f} s" for r, v in s.items()) +
                 f". Other work kept {load:.2f} cores busy (median over the settings).")
    rows = {}
    for p in entry["points"]:
        rows.setdefault(p["setting"], {})[p["renderer"]] = p
    lines += ["", "| setting | sfftrace wall s | sfftrace inside s | sfftrace RMSE | "
              "rtrace wall s | rtrace RMSE | rtrace / sfftrace, wall | inside |",
              "|---|---|---|---|---|---|---|---|"]
    for setting, pair in rows.items():
        sf, rt = pair.get("sfftrace"), pair.get("rtrace")
        cells = [fmt_s(sf["wall_s"]), fmt_s(sf["net_s"]), fmt_e(sf["rmse"])] if sf \
            else ["–"] * 3
        cells += [fmt_s(rt["wall_s"]), fmt_e(rt["rmse"])] if rt else ["–"] * 2
        cells += [f"{rt['wall_s'] / sf['wall_s']:.2f}", f"{rt['net_s'] / sf['net_s']:.2f}"] \
            if sf and rt else ["–"] * 2
        lines.append(f"| {setting} | " + " | ".join(cells) + " |")
    for key, what in (("wall_s", "wall time"), ("net_s", "time inside the renderer")):
        rows = equal_time(entry, key)
        if not rows:
            continue
        same, best = verdict_counts(rows)
        lines += ["", f"At equal {what}: on the same curve, sfftrace's error is {same}; over all "
                  f"of sfftrace's settings, against the {len(distinct(rows))} rtrace settings, "
                  f"it is {best}."]
        lost = [r for r in distinct(rows) if r["any_is"] in ("higher", "slower")]
        if lost:
            lines.append("rtrace settings that no sfftrace setting matches in no more time: "
                         + "; ".join(r["setting"] + ("" if r["any"] else " (none as fast)")
                                     for r in lost) + ".")
    return lines


def distinct(rows):
    """One row per rtrace setting (a setting on several curves is counted once)."""
    return list({r["key"]: r for r in rows}.values())


def verdict_counts(rows):
    def count(items, field):
        c = {v: sum(r[field] == v for r in items) for v in ("lower", "equal", "higher",
                                                             "slower")}
        return (f"lower at {c['lower']}, equal at {c['equal']}, higher at {c['higher']}, "
                f"none as fast at {c['slower']}")
    return (count(rows, "same_is") + f" of {len(rows)} curve points",
            count(distinct(rows), "any_is"))


def candidate_table(report, key, what):
    """For each sfftrace setting measured on most scenes: is there an rtrace setting with a
    lower error (by more than 3 %) in no more time? A default should have none."""
    def base(setting):
        return re.sub(r", light N\d+$", "", setting)
    scenes = [e for e in report["scenes"]
              if any(p["renderer"] == "rtrace" for p in e["points"])]
    def own(e):
        """sfftrace's points at the scene's sampling-curve light count (if it has one)."""
        light = next((p["light_samples"] for p in e["points"] if p["key"] == "s-p0"), None)
        return {base(p["setting"]): p for p in e["points"]
                if p["renderer"] == "sfftrace" and p["light_samples"] == light}
    names = {}
    for e in scenes:
        for name in own(e):
            names.setdefault(name, set()).add(e["scene"])
    keep = [n for n, where in names.items() if len(where) >= max(1, len(scenes) - 2)]
    lines = [f"## Default candidates ({what}): the rtrace setting, if any, with a lower error "
             "in no more time", "",
             "| sfftrace setting | " + " | ".join(e["scene"] for e in scenes) + " |",
             "|---" * (len(scenes) + 1) + "|"]
    for name in keep:
        cells = []
        for e in scenes:
            me = own(e).get(name)
            if me is None:
                cells.append("–")
                continue
            better = [q for q in e["points"] if q["renderer"] == "rtrace"
                      and q[key] <= me[key] and q["rmse"] < 0.97 * me["rmse"]]
            if better:
                b = min(better, key=lambda q: q["rmse"])
                cells.append(f"{base(b['setting'])}: {fmt_e(b['rmse'])} < {fmt_e(me['rmse'])}")
            else:
                cells.append("none")
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    return lines + [""]


def verdict_table(report):
    lines = ["## Equal time: sfftrace's best setting in no more time than each rtrace setting",
             "", "Counts of rtrace settings where sfftrace's lowest error in no more time is "
             "lower / equal (within 3 %) / higher than rtrace's, or where no sfftrace setting is "
             "as fast.", "",
             "| scene | rtrace settings | wall time: lower / equal / higher / none as fast | "
             "time inside the renderer: lower / equal / higher / none as fast |",
             "|---|---|---|---|"]
    for e in report["scenes"]:
        cells = []
        for key in ("wall_s", "net_s"):
            rows = distinct(equal_time(e, key))
            c = {v: sum(r["any_is"] == v for r in rows) for v in ("lower", "equal", "higher",
                                                                  "slower")}
            cells.append(f"{c['lower']} / {c['equal']} / {c['higher']} / {c['slower']}")
        if rows:
            lines.append(f"| {e['scene']} | {len(rows)} | {cells[0]} | {cells[1]} |")
    return lines + [""]


def pareto(entry, renderer, key):
    pts = sorted((p for p in entry["points"] if p["renderer"] == renderer), key=lambda p: p[key])
    front, best = [], math.inf
    for p in pts:
        if p["rmse"] < best:
            front.append(p)
            best = p["rmse"]
    return front


def summary_tables(report):
    lines = []
    for key, what in (("wall_s", "wall time"), ("net_s", "time inside the renderer")):
        lines += [f"## Fastest settings for an error (Pareto fronts, {what})", "",
                  "| scene | renderer | settings on the front: setting (s, RMSE) |",
                  "|---|---|---|"]
        for e in report["scenes"]:
            for r in ("sfftrace", "rtrace"):
                front = pareto(e, r, key)
                if front:
                    lines.append(f"| {e['scene']} | {r} | " + ", ".join(
                        f"{p['setting']} ({fmt_s(p[key])}, {fmt_e(p['rmse'])})"
                        for p in front) + " |")
        lines.append("")
    return lines


def markdown(report):
    m = report["machine"]
    lines = [f"Machine: {m['cpu']}, {m['cpus']} cores, {m['memory_gib']} GiB; "
             f"{m['sfftrace_version']} built {m['sfftrace_built']}; rtrace {report['rtrace']}; "
             f"run {m['date']}, harness {m['harness_git']}.",
             f"Command: `{report['command']}`", ""]
    if any(p["renderer"] == "rtrace" for e in report["scenes"] for p in e["points"]):
        lines += verdict_table(report)
        lines += candidate_table(report, "net_s", "time inside the renderer")
        lines += candidate_table(report, "wall_s", "wall time")
    lines += summary_tables(report)
    for e in report["scenes"]:
        lines += [""] + scene_tables(e)
    return "\n".join(lines) + "\n"


# ---------------------------------------------------------------------------------------

def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--rtrace", help="the reference rtrace binary (only sfftrace runs "
                        "without it)")
    parser.add_argument("--sfftrace", default=str(REPO / "build" / "sfftrace"),
                        help="the sfftrace binary (default: build/sfftrace)")
    parser.add_argument("--scenes", default=",".join(DEFAULT_SCENES),
                        help=f"comma-separated, of: {', '.join(scene_table())} "
                             f"(default: {','.join(DEFAULT_SCENES)})")
    parser.add_argument("--size", type=int, default=256, help="image side (default 256)")
    parser.add_argument("--repeat", type=int, default=3,
                        help="runs per setting, the median wall time is kept (default 3)")
    parser.add_argument("--max-point-seconds", type=float, default=30.0,
                        help="a setting whose runs took longer than this in all is not run "
                             "again (default 30)")
    add_max_other_load_argument(parser)
    parser.add_argument("--no-check", action="store_true",
                        help="skip the second reference that checks convergence")
    parser.add_argument("--out-dir", type=Path,
                        default=Path(tempfile.gettempdir()) / "sfftrace-time-error",
                        help="work files and the cached references")
    parser.add_argument("--plots", type=Path, default=REPO / "docs" / "perf",
                        help="folder for the PNGs (default docs/perf)")
    parser.add_argument("--json", type=Path, help="results (default OUT_DIR/time_error.json)")
    parser.add_argument("--markdown", type=Path, help="also write the tables here")
    parser.add_argument("--replot", type=Path, metavar="JSON",
                        help="only redraw the plots and tables from a results file")
    args = parser.parse_args()

    if args.replot:
        report = json.loads(args.replot.read_text())
    else:
        table = scene_table()
        names = [n.strip() for n in args.scenes.split(",") if n.strip()]
        unknown = [n for n in names if n not in table]
        if unknown:
            parser.error(f"unknown scene(s) {', '.join(unknown)}; known: {', '.join(table)}")
        resolve_tools(parser, args, ("sfftrace", "rtrace"))
        args.out_dir = args.out_dir.resolve()
        args.work = args.out_dir / "work"
        args.work.mkdir(parents=True, exist_ok=True)
        report = {"machine": machine_info(args.sfftrace), "rtrace": args.rtrace,
                  "size": args.size, "repeat": args.repeat,
                  "command": " ".join(["bench/time_error.py", *sys.argv[1:]]), "scenes": []}
        json_path = args.json or args.out_dir / "time_error.json"
        json_path.parent.mkdir(parents=True, exist_ok=True)
        for name in names:
            report["scenes"].append(measure_scene(args, name, table[name]))
            json_path.write_text(json.dumps(report, indent=1) + "\n")  # after every scene
        print(f"results: {json_path}", file=sys.stderr)
    m = report["machine"]
    machine = f"{m['cpu']}, {m['cpus']} cores"
    args.plots.mkdir(parents=True, exist_ok=True)
    for e in report["scenes"]:
        png = args.plots / f"time_error_{e['scene']}_{e['size']}.png"
        plot_scene(e, png, machine)
        print(f"plot: {png}", file=sys.stderr)
    tables = markdown(report)
    if args.markdown:
        args.markdown.write_text(tables)
    print(tables)


if __name__ == "__main__":
    main()
