#!/usr/bin/env python3
"""Write an SFF scene of N random spheres or N random triangles, for scaling runs.

    bench/gen_scene.py spheres 100000 -o /tmp/spheres_1e5.sff
    bench/gen_scene.py triangles 1000000 -o /tmp/tris_1e6.sff --seed 7

The primitives fill the cube [-1, 1]^3 uniformly at random; their size shrinks as N^(-1/3)
so that they take the same share of the cube's volume (spheres) or surface per unit volume
(triangles) at every N, and an eye ray meets about the same depth of clutter.  Three
surfaces (one of them reflective) and two point lights keep the ray mix close to the SPD
scenes.  The title line carries the reference rtrace's limit words (+O +S +L), as scn2sff
writes them (+O with room for rtrace's bounding clusters, see rtrace_objects); bench/run_bench.py
passes them on to rtrace.  The output is streamed, so N = 1e7
works (spheres: about 40 bytes each, triangles: about 110 bytes each).
"""

import argparse
import math
import random
import sys

SURFACES = (
    "1 0.9 0.3 0.2 0.8 0.8 0.8 0.2 0.2 0.2 20 0.5 0 0 0",
    "1 0.2 0.6 0.9 0.7 0.7 0.7 0.3 0.3 0.3 40 0.3 0 0 0",
    "1 0.9 0.9 0.9 0.3 0.3 0.3 0.7 0.7 0.7 100 0.9 0 0 0",
)
LIGHTS = (
    "1 4 5 6 2 2 2",
    "1 -5 4 3 1.5 1.5 1.5",
)
# The share of the cube's volume the spheres take.
SPHERE_FILL = 0.05
# Triangle edge length in units of the mean spacing N^(-1/3).
TRIANGLE_SIZE = 0.8
# Records per write() call.
CHUNK = 10000


def rtrace_objects(count):
    """The +O word the reference rtrace needs for `count` primitives.

    rtrace's object table holds the primitives and the bounding clusters it adds (halving
    splits leave clusters of 2 to 4 objects: up to 2/3 of a cluster per primitive, 5221 of
    them for 10000 spheres), and it sizes the table as +O * 1.5 (cluster size 4, params.c).
    +O equal to the count is therefore too few ("too many OBJECTS and CLUSTERS" from 10^4
    spheres on); twice the count is enough.
    """
    return 2 * count


def header(kind, count, objects):
    """The View, Colors, Lights and Surfaces sections, and the Objects header."""
    limits = f"+O{rtrace_objects(objects)} +S{len(SURFACES)} +L{len(LIGHTS)}"
    return "\n".join([
        f"{limits} - gen_scene.py: {count} random {kind}",
        "2.6 2.1 3.4 - eye",
        "0 0 0 - look",
        "0 1 0 - up",
        "20 20 - half-angles",
        "Colors",
        "0.1 0.1 0.2 - background",
        "0 0 0 - ambient",
        "Lights",
        *LIGHTS,
        "",
        "Surfaces",
        *SURFACES,
        "",
        "Objects",
        "",
    ])


def write_spheres(out, count, rng):
    radius = (SPHERE_FILL * 8.0 / count * 3.0 / (4.0 * math.pi)) ** (1.0 / 3.0)
    out.write(header("spheres", count, count))
    lines = []
    for _ in range(count):
        x, y, z = (rng.uniform(-1.0, 1.0) for _ in range(3))
        surface = rng.randint(1, len(SURFACES))
        lines.append(f"1 {surface} 1 {x:.6f} {y:.6f} {z:.6f} {radius:.6g}\n")
        if len(lines) == CHUNK:
            out.write("".join(lines))
            lines.clear()
    out.write("".join(lines))
    out.write("\n")


def random_unit(rng):
    z = rng.uniform(-1.0, 1.0)
    phi = rng.uniform(0.0, 2.0 * math.pi)
    s = math.sqrt(1.0 - z * z)
    return s * math.cos(phi), s * math.sin(phi), z


def write_triangles(out, count, rng):
    """One polygon block per surface: index lines, an empty line, vertex lines."""
    edge = TRIANGLE_SIZE * 2.0 / count ** (1.0 / 3.0)
    out.write(header("triangles", count, count))
    per_surface = [count // len(SURFACES)] * len(SURFACES)
    per_surface[0] += count - sum(per_surface)
    for surface, n in enumerate(per_surface, start=1):
        out.write(f"5 {surface} 1 0 0 0 1 1 1 -\n")
        for start in range(0, n, CHUNK):
            stop = min(n, start + CHUNK)
            out.write("".join(
                f"3 {3 * i + 1} {3 * i + 2} {3 * i + 3}\n" for i in range(start, stop)))
        out.write("\n")
        for start in range(0, n, CHUNK):
            lines = []
            for _ in range(start, min(n, start + CHUNK)):
                centre = [rng.uniform(-1.0, 1.0) for _ in range(3)]
                for _ in range(3):
                    d = random_unit(rng)
                    lines.append(" ".join(
                        f"{c + 0.5 * edge * e:.6f}" for c, e in zip(centre, d)) + "\n")
            out.write("".join(lines))
        out.write("\n")


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("kind", choices=("spheres", "triangles"))
    parser.add_argument("count", type=float, help="number of primitives (1e6 is accepted)")
    parser.add_argument("-o", "--output", default="-", help="SFF file to write (default stdout)")
    parser.add_argument("--seed", type=int, default=1)
    args = parser.parse_args()
    count = int(args.count)
    if count < 1:
        parser.error("count must be at least 1")
    rng = random.Random(args.seed)
    write = write_spheres if args.kind == "spheres" else write_triangles
    if args.output == "-":
        write(sys.stdout, count, rng)
    else:
        with open(args.output, "w", encoding="ascii", buffering=1 << 20) as out:
            write(out, count, rng)


if __name__ == "__main__":
    main()
