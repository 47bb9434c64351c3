#!/usr/bin/env python3
"""The suite of maps that measures the whole own-map recipe (issue 27).

Generates five maps and runs, on each, the commands a user runs:
  diffeocert train    --safe-set MAP --goal G [--epochs E] --no-report --out M
  diffeocert certify  --model M --safe-set MAP --max-speed 1 --json C     (lambda for V = 1 m/s)
  diffeocert evaluate --model M --safe-set MAP --json R                   (its grid, as a cross-check)
  diffeocert plan     --certificate C --starts P --goals P --skip-outside --flow finite-time ...
and writes one Markdown table (and the same rows as JSON): proved coverage,
certified kappa, lambda for V = 1 m/s, path length over geodesic of the path
`plan --certificate` follows between every pair of a fixed grid of points in
X' (median, 95th percentile, worst), training and certification wall time.

On the maps with holes (lroom, warehouse, floor) a second row, "<map> (sphere
world)": the same recipe with `train --sphere-world` (holes mapped into disks
of z-space; `certify` takes the disks from the model's metadata), whose
planned path is the sphere world's shortest z-path among the disks, not the
straight z-line. So that both rows are measured alike, path quality comes
from `plan` for both: the straight z-line for the single ball, the shortest
z-path for the sphere world. The grid is evaluate's (train/path_quality.h:
cell centres of a 2 m grid over the safe set's bounding box, at least 0.5 m
inside it), which `evaluate` does not write out: the script builds it again
from the certificate's WKT into P (a CSV), checks that it has as many points
as evaluate's `candidates`, and `plan --skip-outside` keeps those in each
row's X'. Ratios over unordered pairs; quantiles by the nearest rank, as
evaluate's.

  python3 scripts/map-suite.py [--epochs E] [--maps a,b] [--out DIR] [--binary B]
  python3 scripts/map-suite.py --quick ...   one small map, few epochs, and a check
                                             of the table it wrote (ctest map_suite_quick)

Maps (world metres): corridor (the paper's, 16 x 16 m); lroom (an L-shaped
room with a pillar); office (three rooms joined by doors); warehouse (12
shelves in two rows: 12 holes); floor (a ROS occupancy map, PGM + YAML at
5 cm, of a 20 x 15 m building floor with rooms, doors and furniture).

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


# The maps with holes, which get the sphere-world row too.
HOLED = ("lroom", "warehouse", "floor")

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


def wkt_rings(wkt):
    """Every ring of a WKT POLYGON or MULTIPOLYGON, each a list of (x, y)."""
    return [[tuple(float(v) for v in p.split()) for p in body.split(",")]
            for body in re.findall(r"\(([^()]*)\)", wkt)]


def segment_distance(px, py, ax, ay, bx, by):
    dx, dy = bx - ax, by - ay
    l2 = dx * dx + dy * dy
    t = 0.0 if l2 == 0 else max(0.0, min(1.0, ((px - ax) * dx + (py - ay) * dy) / l2))
    return math.hypot(px - (ax + t * dx), py - (ay + t * dy))


def grid_points(wkt, step=2.0, margin=0.5):
    """evaluate's candidate points (train/path_quality.cpp, the same loop): the
    cell centres of a `step` grid over the safe set's bounding box, strictly
    inside (even-odd over every ring) and at least `margin` from every ring."""
    rings = wkt_rings(wkt)
    xs = [p[0] for r in rings for p in r]
    ys = [p[1] for r in rings for p in r]
    points = []
    x = min(xs) + 0.5 * step
    while x < max(xs):
        y = min(ys) + 0.5 * step
        while y < max(ys):
            inside, distance = False, math.inf
            for r in rings:
                for (ax, ay), (bx, by) in zip(r, r[1:]):
                    if (ay > y) != (by > y) and x < ax + (y - ay) * (bx - ax) / (by - ay):
                        inside = not inside
                    distance = min(distance, segment_distance(x, y, ax, ay, bx, by))
            if inside and distance >= margin:
                points.append((x, y))
            y += step
        x += step
    return points


def quantile(values, q):
    """The nearest-rank q-quantile, as train::Quantile."""
    v = sorted(values)
    return v[min(max(int(math.ceil(q * len(v))), 1), len(v)) - 1]


def plan_quality(args, label, stem, cert, grid_csv, grid, folder):
    """Path/geodesic over the unordered pairs of grid points in the certificate's
    X', of the path `plan --certificate` follows. Lambda 1 and the constant-speed
    time law so that every path is followed to its end (arrival at L); the
    length is plan's refined polyline."""
    c = json.load(open(cert))
    plan = os.path.join(folder, stem + ".plan.json")
    t_final = 10 * c["radius"] + 1  # z-length of any path in Z, in z units per second at lambda 1, with room
    code, wall, _ = run([args.binary, "plan", "--certificate", cert, "--starts", grid_csv, "--goals", grid_csv,
                         "--skip-outside", "--flow", "finite-time", "--lambda", "1", "--t-final", "%.17g" % t_final,
                         "--json", plan], os.path.join(folder, stem + ".plan.log"))
    if code != 0:
        sys.exit("map-suite: %s: plan exited %d (see %s.plan.log)" % (label, code, stem))
    j = json.load(open(plan))

    def index(p):  # plan writes the ends back through the normalisation: the nearest grid point
        i = min(range(len(grid)), key=lambda k: math.hypot(grid[k][0] - p[0], grid[k][1] - p[1]))
        if math.hypot(grid[i][0] - p[0], grid[i][1] - p[1]) > 1e-6:
            sys.exit("map-suite: %s: plan's end (%r, %r) is no grid point" % (label, p[0], p[1]))
        return i
    ratios, points, outside, not_arrived = [], set(), 0, 0
    for pair in j["pairs"]:
        a, b = index(pair["start"]), index(pair["goal"])
        points.update((a, b))
        outside += pair.get("samples_outside_safe_set", 0)
        if a >= b:  # b -> a is the same curve as a -> b; a -> a has no ratio
            continue
        if pair.get("finite_time_arrival") is None or pair["finite_time_arrival"] > t_final:
            not_arrived += 1
        ratios.append(pair["path_to_geodesic"])
    if not_arrived:
        sys.exit("map-suite: %s: %d paths not followed to their end by t = %g" % (label, not_arrived, t_final))
    out = {"points": len(points), "pairs": len(ratios), "samples_outside_safe_set": outside,
           "z_path": j.get("z_path", "straight z-line"), "plan_seconds": wall}
    if ratios:
        out.update({"path_over_geodesic_median": quantile(ratios, 0.5),
                    "path_over_geodesic_p95": quantile(ratios, 0.95),
                    "path_over_geodesic_max": quantile(ratios, 1.0),
                    "path_over_geodesic_min": min(ratios)})
    return out


def safety_verdict(c):
    """The safety proof's verdict (gates such as max_speed aside). With a sphere
    world it needs the disks' proof too (hole rings inside their disks, the
    disks disjoint and in the ball), which `safety_verdict` leaves out."""
    verdict = c.get("safety_verdict", c.get("verdict"))
    disks = get(c, "properties", "sphere_world", "status")
    if disks is not None and verdict == "certified" and disks != "certified":
        return disks
    return verdict


def train_and_certify(args, name, label, stem, path, goal, folder, extra):
    model = os.path.join(folder, stem + ".safetensors")
    cert = os.path.join(folder, stem + ".cert.json")
    train = [args.binary, "train", "--safe-set", path, "--goal", "%g,%g" % goal, "--no-report", "--out", model]
    if args.epochs:
        train += ["--epochs", str(args.epochs)]
    code, train_wall, train_cpu = run(train + extra, os.path.join(folder, stem + ".train.log"))
    if code != 0:
        sys.exit("map-suite: %s: train exited %d (see %s.train.log)" % (label, code, stem))
    code, cert_wall, cert_cpu = run([args.binary, "certify", "--model", model, "--safe-set", path, "--max-speed", "1",
                                     "--no-figures", "--json", cert], os.path.join(folder, stem + ".certify.log"))
    if code not in (0, 1, 2) or not os.path.exists(cert):
        sys.exit("map-suite: %s: certify exited %d (see %s.certify.log)" % (label, code, stem))
    c = json.load(open(cert))
    row = {
        "map": label,
        "description": MAPS[name][0],
        "goal": list(goal),
        "verdict": safety_verdict(c),
        "area": get(c, "safe_set", "area"),
        "coverage": get(c, "properties", "coverage", "proved", "lower"),
        "kappa": get(c, "properties", "stability", "kappa", "upper_bound"),
        "lambda_for_1_m_per_s": get(c, "properties", "max_speed", "lambda"),
        "speed_at_lambda_1": get(c, "properties", "max_speed", "speed_at_lambda_1"),
        "disks": len(get(c, "properties", "sphere_world", "disks") or []),
        "train_seconds": train_wall,
        "train_cpu_seconds": train_cpu,
        "certify_seconds": cert_wall,
        "certify_cpu_seconds": cert_cpu,
        "epochs": args.epochs or 2000,
    }
    for k in ("pairs", "path_over_geodesic_median", "path_over_geodesic_p95", "path_over_geodesic_max"):
        row[k] = None
    return row, model, cert


def measure(name, args, folder):
    """The single-ball row and, on a map with holes, the sphere-world row."""
    path, goal = write_map(name, folder)
    row, model, cert = train_and_certify(args, name, name, name, path, goal, folder, [])
    evaluation = os.path.join(folder, name + ".evaluate.json")
    code, eval_wall, _ = run([args.binary, "evaluate", "--model", model, "--safe-set", path, "--json", evaluation],
                             os.path.join(folder, name + ".evaluate.log"))
    if code != 0:
        sys.exit("map-suite: %s: evaluate exited %d (see %s.evaluate.log)" % (name, code, name))
    e = json.load(open(evaluation)).get("path_quality", {})
    # The grid, from the set certify read (the PGM's polygon for the floor), checked against evaluate's.
    grid = grid_points(json.load(open(cert))["safe_set"]["wkt"])
    if len(grid) != e.get("candidates"):
        sys.exit("map-suite: %s: the script's grid has %d points, evaluate's %s: not the same grid"
                 % (name, len(grid), e.get("candidates")))
    grid_csv = os.path.join(folder, name + ".grid.csv")
    with open(grid_csv, "w") as f:
        f.write("".join("%r,%r\n" % p for p in grid))
    # evaluate's own numbers (straight z-lines, 128 samples a path) for the cross-check.
    row["evaluate"] = {k: e.get(k) for k in ("candidates", "points", "pairs")}
    row["evaluate"].update({"path_over_geodesic_" + k: get(e, "length_ratio", k) for k in ("median", "p95", "max")})
    row["evaluate_seconds"] = eval_wall
    rows = [row]
    if name in HOLED:
        sw, _, sw_cert = train_and_certify(args, name, name + " (sphere world)", name + "-sphere-world", path, goal,
                                           folder, ["--sphere-world"])
        sw["cert"], sw["stem"] = sw_cert, name + "-sphere-world"
        rows.append(sw)
    row["cert"], row["stem"] = cert, name
    for r in rows:
        cert_r, stem = r.pop("cert"), r.pop("stem")
        if r["verdict"] == "certified":  # plan --certificate plans only from a proof
            r.update(plan_quality(args, r["map"], stem, cert_r, grid_csv, grid, folder))
    return rows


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
    ("disks", "disks", "%s"),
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
    lines.append("%d epochs per map (`--epochs %s`); path/geodesic over every pair of the points of a 2 m grid "
                 "at least 0.5 m from the walls (`diffeocert evaluate`'s grid, train/path_quality.h, written by "
                 "the script to a CSV) that lie in the row's X', of the path `plan --certificate` follows: the "
                 "straight z-line for the single ball, the shortest z-path among the disks for a sphere world "
                 "(both rows measured by `plan`, so alike; the rows' X' differ, hence their pairs); "
                 "times are wall seconds of the whole command." % (rows[0]["epochs"], args.epochs or "default"))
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


def check_rows(rows):
    """The reduced form's checks of the measurements against independent sources."""
    by = {r["map"]: r for r in rows}
    ball, sw = by.get("lroom"), by.get("lroom (sphere world)")
    if ball is None or sw is None:
        return "the lroom rows (single ball and sphere world) are not both there"
    if sw["disks"] < 1:
        return "lroom (sphere world): the certificate has no disk"
    for r in (ball, sw):
        if r["samples_outside_safe_set"]:  # plan checks every sample against the map
            return "%s: %d planned samples outside the safe set" % (r["map"], r["samples_outside_safe_set"])
        if r["path_over_geodesic_min"] < 1 - 1e-3:  # no path is shorter than the geodesic
            return "%s: a path shorter than its geodesic (ratio %.6f)" % (r["map"], r["path_over_geodesic_min"])
    # The single ball's straight z-lines by plan against evaluate's own (train/path_quality.cpp).
    e = ball["evaluate"]
    if (ball["points"], ball["pairs"]) != (e["points"], e["pairs"]):
        return "lroom: plan kept %d points (%d pairs), evaluate %d (%d)" % (
            ball["points"], ball["pairs"], e["points"], e["pairs"])
    for k in ("median", "p95", "max"):
        mine, theirs = ball["path_over_geodesic_" + k], e["path_over_geodesic_" + k]
        if abs(mine - theirs) > 0.01 * theirs:
            return "lroom: path/geodesic %s by plan %.4f, by evaluate %.4f" % (k, mine, theirs)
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
        for r in measure(n, args, args.out):
            rows.append(r)
            print("map-suite: %s: %s" % (r["map"], json.dumps(r)), file=sys.stderr, flush=True)
    md = os.path.join(args.out, "map-suite.md")
    with open(md, "w") as f:
        f.write(table(rows, args))
    with open(os.path.join(args.out, "map-suite.json"), "w") as f:
        json.dump(rows, f, indent=1)
    sys.stdout.write(open(md).read())
    if args.quick:
        problem = check_table(md) or check_rows(rows)
        if problem:
            sys.exit("map-suite --quick: " + problem)
        print("map-suite --quick: the table has finite numbers and a certified verdict on both lroom rows; plan's "
              "straight z-lines agree with evaluate's; no planned sample outside the map")


if __name__ == "__main__":
    main()
