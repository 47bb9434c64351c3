#!/usr/bin/env python3
"""The suite of maps that measures the whole own-map recipe (issue 27).

Generates five maps and runs, on each, the commands a user runs:
  diffeocert train    --safe-set MAP --goal G [--epochs E] --no-report --out M
  diffeocert certify  --model M --safe-set MAP --max-speed 1 --json C     (lambda for V = 1 m/s)
  diffeocert evaluate --model M --safe-set MAP --json R                   (all-pairs path quality)
and writes one Markdown table (and the same rows as JSON): proved coverage,
certified kappa, lambda for V = 1 m/s, path length over geodesic of the
straight z-line between every pair of a fixed grid of points in X' (median,
95th percentile, worst; train/path_quality.h), training and certification
wall time.

  python3 scripts/map-suite.py [--epochs E] [--maps a,b] [--out DIR] [--binary B]
  python3 scripts/map-suite.py --quick ...   one small map, few epochs, and a check
                                             of the table it wrote (ctest map_suite_quick)

Maps (world metres): corridor (the paper's, 16 x 16 m); lroom (an L-shaped
room with a pillar); office (three rooms joined by doors); warehouse (12
shelves in two rows: 12 holes); floor (a ROS occupancy map, PGM + YAML at
5 cm, of a 20 x 15 m building floor with rooms, doors and furniture).

TODO(sphere-world): on the maps with holes (lroom, warehouse, floor) add the
sphere-world model's row beside the single-ball one once `train` can train it
(issue of the sphere-world helper); until then there is no such column.
Standard library only (no numpy): the CI machine has python3 and nothing else.
"""

import argparse
import json
import math
import os
import re
import resource
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)


def rect(x0, y0, x1, y1):
    """A closed ring, counter-clockwise."""
    return [(x0, y0), (x1, y0), (x1, y1), (x0, y1), (x0, y0)]


def wkt_polygon(outer, holes=()):
    def ring(r):
        return "(" + ", ".join("%g %g" % p for p in r) + ")"
    return "POLYGON (" + ", ".join([ring(outer)] + [ring(h) for h in holes]) + ")"


def corridor():
    return ("POLYGON ((-8 -8, -2 -8, -2 0, -4 0, -4 -4, -6 -4, -6 4, 6 4, 6 -4, 4 -4, 4 0, 2 0, 2 -8, "
            "8 -8, 8 8, -8 8, -8 -8))"), (0, 6)


def lroom():
    # 12 x 12 m with the upper right 7 x 7 m cut away; a 1 m pillar in the corner square.
    outer = [(0, 0), (12, 0), (12, 5), (5, 5), (5, 12), (0, 12), (0, 0)]
    return wkt_polygon(outer, [rect(2, 2, 3, 3)]), (1.5, 10.5)


def office():
    # Three 6 x 8 m rooms side by side, 0.2 m walls between them, each with a 1 m door.
    outer = [(0, 0), (6, 0), (6, 3.5), (6.2, 3.5), (6.2, 0), (12.2, 0), (12.2, 3.5), (12.4, 3.5),
             (12.4, 0), (18.4, 0), (18.4, 8), (12.4, 8), (12.4, 4.5), (12.2, 4.5), (12.2, 8),
             (6.2, 8), (6.2, 4.5), (6, 4.5), (6, 8), (0, 8), (0, 0)]
    return wkt_polygon(outer), (3, 6)


def warehouse():
    # 30 x 20 m; 12 shelves of 1 x 7 m in two rows (aisles 3 m wide, a 2 m cross aisle).
    holes = [rect(x, y, x + 1, y + 7) for x in (4, 8, 12, 16, 20, 24) for y in (2, 11)]
    return wkt_polygon(rect(0, 0, 30, 20), holes), (2, 10)


def floor_pgm(path_yaml):
    """A ROS map: 20 x 15 m at 5 cm (400 x 300 cells), 0.2 m outer walls, an
    interior wall with two doors splitting a corridor from three rooms, and
    furniture (desks, cabinets, a table). Trinary: 0 occupied, 254 free."""
    res, w, h = 0.05, 400, 300
    occupied = []  # rectangles in metres

    def wall(x0, y0, x1, y1):
        occupied.append((x0, y0, x1, y1))
    wall(0, 0, 20, 0.2); wall(0, 14.8, 20, 15); wall(0, 0, 0.2, 15); wall(19.8, 0, 20, 15)
    # The corridor y in [0.2, 3]; rooms above y = 3.2, walls at x = 7 and x = 13.
    for x0, x1 in ((0.2, 2.5), (3.5, 9.5), (10.5, 16.5), (17.5, 19.8)):  # doors at 2.5-3.5, 9.5-10.5, 16.5-17.5
        wall(x0, 3.0, x1, 3.2)
    for x in (7.0, 13.0):
        wall(x, 3.2, x + 0.2, 15)
    # Furniture.
    for x0, y0, x1, y1 in ((1, 12, 3, 13.5), (4, 12, 6, 13.5), (1, 7, 2.5, 9),          # room 1: desks, cabinet
                           (9, 8, 11, 10), (8, 13.5, 12, 14.4),                       # room 2: table, shelf
                           (14.5, 5, 16, 6), (17, 5, 18.5, 6), (14.5, 11, 18.5, 12.5),  # room 3: desks, bench
                           (5, 1, 6, 1.6), (12, 1, 13.5, 1.6)):                       # corridor: benches
        occupied.append((x0, y0, x1, y1))
    rows = []
    for r in range(h):  # PGM row 0 is the top: world y = (h - 1 - r + 0.5) * res
        y = (h - 1 - r + 0.5) * res
        row = bytearray(b"\xfe" * w)
        for x0, y0, x1, y1 in occupied:
            if y0 <= y <= y1:
                for c in range(max(0, int(x0 / res)), min(w, int(math.ceil(x1 / res)))):
                    row[c] = 0
        rows.append(bytes(row))
    pgm = os.path.splitext(path_yaml)[0] + ".pgm"
    with open(pgm, "wb") as f:
        f.write(b"P5\n%d %d\n255\n" % (w, h) + b"".join(rows))
    with open(path_yaml, "w") as f:
        f.write("image: %s\nresolution: %g\norigin: [0.0, 0.0, 0.0]\nnegate: 0\n"
                "occupied_thresh: 0.65\nfree_thresh: 0.196\n" % (os.path.basename(pgm), res))
    return (10, 1.6)


MAPS = {
    "corridor": ("the paper's corridor, 16 x 16 m", corridor),
    "lroom": ("L-shaped room with a pillar (12 x 12 m, 1 hole)", lroom),
    "office": ("office: three rooms joined by doors (18.4 x 8 m)", office),
    "warehouse": ("warehouse: 12 shelves in two rows (30 x 20 m, 12 holes)", warehouse),
    "floor": ("ROS occupancy map at 5 cm: building floor with furniture (20 x 15 m)", None),
}


def write_map(name, folder):
    if name == "floor":
        path = os.path.join(folder, "floor.yaml")
        return path, floor_pgm(path)
    wkt, goal = MAPS[name][1]()
    path = os.path.join(folder, name + ".wkt")
    with open(path, "w") as f:
        f.write(wkt + "\n")
    return path, goal


def run(cmd, log):
    """Runs a command; returns (exit code, wall seconds, CPU seconds of the child)."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.monotonic()
    with open(log, "w") as out:
        code = subprocess.call(cmd, stdout=out, stderr=subprocess.STDOUT)
    wall = time.monotonic() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return code, wall, cpu


def get(j, *keys):
    for k in keys:
        if not isinstance(j, dict) or k not in j:
            return None
        j = j[k]
    return j


def measure(name, args, folder):
    bin_ = args.binary
    path, goal = write_map(name, folder)
    model = os.path.join(folder, name + ".safetensors")
    cert = os.path.join(folder, name + ".cert.json")
    evaluation = os.path.join(folder, name + ".evaluate.json")
    train = [bin_, "train", "--safe-set", path, "--goal", "%g,%g" % goal, "--no-report", "--out", model]
    if args.epochs:
        train += ["--epochs", str(args.epochs)]
    code, train_wall, train_cpu = run(train, os.path.join(folder, name + ".train.log"))
    if code != 0:
        sys.exit("map-suite: %s: train exited %d (see %s.train.log)" % (name, code, name))
    code, cert_wall, cert_cpu = run([bin_, "certify", "--model", model, "--safe-set", path, "--max-speed", "1",
                                     "--no-figures", "--json", cert], os.path.join(folder, name + ".certify.log"))
    if code not in (0, 1, 2) or not os.path.exists(cert):
        sys.exit("map-suite: %s: certify exited %d (see %s.certify.log)" % (name, code, name))
    code, eval_wall, _ = run([bin_, "evaluate", "--model", model, "--safe-set", path, "--json", evaluation],
                             os.path.join(folder, name + ".evaluate.log"))
    if code != 0:
        sys.exit("map-suite: %s: evaluate exited %d (see %s.evaluate.log)" % (name, code, name))
    c = json.load(open(cert))
    e = json.load(open(evaluation))
    p = e.get("path_quality", {})
    if not p.get("pairs"):  # no two grid points in X': no ratios (not 0)
        p = {"pairs": p.get("pairs", 0)}
    return {
        "map": name,
        "description": MAPS[name][0],
        "goal": list(goal),
        "verdict": c.get("safety_verdict", c.get("verdict")),
        "area": get(c, "safe_set", "area"),
        "coverage": get(c, "properties", "coverage", "proved", "lower"),
        "kappa": get(c, "properties", "stability", "kappa", "upper_bound"),
        "lambda_for_1_m_per_s": get(c, "properties", "max_speed", "lambda"),
        "speed_at_lambda_1": get(c, "properties", "max_speed", "speed_at_lambda_1"),
        "pairs": p.get("pairs"),
        "path_over_geodesic_median": get(p, "length_ratio", "median"),
        "path_over_geodesic_p95": get(p, "length_ratio", "p95"),
        "path_over_geodesic_max": get(p, "length_ratio", "max"),
        "train_seconds": train_wall,
        "train_cpu_seconds": train_cpu,
        "certify_seconds": cert_wall,
        "certify_cpu_seconds": cert_cpu,
        "evaluate_seconds": eval_wall,
        "epochs": args.epochs or 2000,
    }


COLUMNS = [  # header, key, format; bounds are rounded their safe way
    ("map", "map", "%s"),
    ("verdict", "verdict", "%s"),
    ("coverage (proved >=)", "coverage", "down4"),
    ("kappa (certified <=)", "kappa", "up4"),
    ("lambda for V = 1 m/s", "lambda_for_1_m_per_s", "down4"),
    ("path/geodesic median", "path_over_geodesic_median", "%.3f"),
    ("p95", "path_over_geodesic_p95", "%.3f"),
    ("worst", "path_over_geodesic_max", "%.3f"),
    ("pairs", "pairs", "%s"),
    ("train s (CPU s)", None, "train"),
    ("certify s (CPU s)", None, "certify"),
]


def cell(row, key, fmt):
    if fmt == "train":
        return "%.0f (%.0f)" % (row["train_seconds"], row["train_cpu_seconds"])
    if fmt == "certify":
        return "%.1f (%.1f)" % (row["certify_seconds"], row["certify_cpu_seconds"])
    v = row[key]
    if v is None:
        return "n/a"
    if fmt in ("down4", "up4"):
        digits = 4 - 1 - int(math.floor(math.log10(abs(v)))) if v != 0 else 4
        scaled = v * 10 ** digits
        r = (math.floor(scaled) if fmt == "down4" else math.ceil(scaled)) / 10 ** digits
        return ("%.*f" % (max(digits, 0), r)) if digits > 0 else "%d" % r
    return fmt % v


def table(rows, args):
    lines = ["| " + " | ".join(h for h, _, _ in COLUMNS) + " |",
             "|" + "---|" * len(COLUMNS)]
    for r in rows:
        lines.append("| " + " | ".join(cell(r, k, f) for _, k, f in COLUMNS) + " |")
    lines.append("")
    lines.append("%d epochs per map (`--epochs %s`); path/geodesic over every pair of a 2 m grid of points of X' "
                 "at least 0.5 m from the walls (the straight z-line, `diffeocert evaluate`); times are wall "
                 "seconds of the whole command." % (rows[0]["epochs"], args.epochs or "default"))
    return "\n".join(lines) + "\n"


def check_table(path):
    """The reduced form's assertion, on the file as written: every row certified, every number finite."""
    rows = [l for l in open(path).read().splitlines() if l.startswith("| ") and not l.startswith("| map ")]
    if not rows:
        return "no rows in " + path
    for l in rows:
        cells = [c.strip() for c in l.strip("|").split("|")]
        if cells[1] != "certified":
            return "%s: verdict %s, expected certified" % (cells[0], cells[1])
        for c in cells[2:]:
            for number in re.findall(r"[-+0-9.eE]+", c):
                try:
                    if not math.isfinite(float(number)):
                        return "%s: non-finite %s" % (cells[0], c)
                except ValueError:
                    return "%s: not a number: %s" % (cells[0], c)
            if c in ("n/a", "", "nan", "inf"):
                return "%s: missing value (%s)" % (cells[0], l)
    return None


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--binary", default=os.path.join(ROOT, "build", "cli", "diffeocert"))
    ap.add_argument("--out", default="map-suite")
    ap.add_argument("--epochs", type=int, default=0, help="training budget per map (default: the recipe's 2000)")
    ap.add_argument("--maps", default=",".join(MAPS), help="comma-separated subset of " + ",".join(MAPS))
    ap.add_argument("--quick", action="store_true",
                    help="the reduced form: lroom only, 40 epochs unless --epochs, then check the table")
    args = ap.parse_args()
    names = ["lroom"] if args.quick else [m for m in args.maps.split(",") if m]
    if args.quick and not args.epochs:
        args.epochs = 40
    for n in names:
        if n not in MAPS:
            sys.exit("map-suite: unknown map %s (known: %s)" % (n, ", ".join(MAPS)))
    os.makedirs(args.out, exist_ok=True)
    rows = []
    for n in names:
        print("map-suite: %s ..." % n, file=sys.stderr, flush=True)
        rows.append(measure(n, args, args.out))
        print("map-suite: %s: %s" % (n, json.dumps(rows[-1])), file=sys.stderr, flush=True)
    md = os.path.join(args.out, "map-suite.md")
    with open(md, "w") as f:
        f.write(table(rows, args))
    with open(os.path.join(args.out, "map-suite.json"), "w") as f:
        json.dump(rows, f, indent=1)
    sys.stdout.write(open(md).read())
    if args.quick:
        problem = check_table(md)
        if problem:
            sys.exit("map-suite --quick: " + problem)
        print("map-suite --quick: the table has finite numbers and a certified verdict")


if __name__ == "__main__":
    main()
