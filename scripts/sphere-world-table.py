#!/usr/bin/env python3
"""The README's "Maps with holes" table (issue 26): the room's single-ball model
against its sphere-world model, each certified with examples/room_pillars.property.yaml
and planned over all pairs of a fixed grid of points in X'.

Columns: what is certified (r, or R and its disks), the proved coverage bracket,
kappa and the speed bound at lambda = 1 (certified, from the certificate), path
length over the geodesic inside the safe set (median, 95th percentile, worst;
`plan --certificate --starts G --goals G --skip-outside`, the grid's points that
are proved in X'), and the training time: the training loop's clock at the last
epoch of the model's committed log (models/M.log.jsonl, field "seconds"; the
models' metadata records no time).

  python3 scripts/sphere-world-table.py [--binary build/cli/diffeocert] [--grid 20]
          [--out docs/sphere-world-table.md] [--work DIR]
  (bounds rounded outward). --reuse: the certificates and plans already in --work.
  --quick: a 4 x 4 grid and 51 samples into the work folder (the ctest's reduced
  form), checking that every number is finite and the verdicts certified.
"""
import argparse, json, math, os, statistics, subprocess, sys, tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
MODELS = (("room-single-ball", "`models/room-single-ball`"), ("room-sphere-world", "`models/room-sphere-world`"))


def run(cmd):
    r = subprocess.run(cmd, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    if r.returncode != 0:
        sys.exit(f"sphere-world-table: exit {r.returncode} from {' '.join(cmd)}:\n{r.stderr}")
    return r


def percentile(xs, q):  # nearest rank
    s = sorted(xs)
    return s[min(len(s) - 1, max(0, math.ceil(q * len(s)) - 1))]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--binary", default=os.path.join(ROOT, "build/cli/diffeocert"))
    ap.add_argument("--grid", type=int, default=20, help="points per side of the grid over [-7, 7]^2")
    ap.add_argument("--samples", type=int, default=201)
    ap.add_argument("--out", default=os.path.join(ROOT, "docs/sphere-world-table.md"))
    ap.add_argument("--work", default=None)
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--reuse", action="store_true", help="use the certificates and plans already in --work")
    a = ap.parse_args()
    if a.quick:
        a.grid, a.samples = 4, 51
    work = a.work or tempfile.mkdtemp(prefix="sphere-world-table.")
    os.makedirs(work, exist_ok=True)
    if a.quick and a.out == ap.get_default("out"):
        a.out = os.path.join(work, "sphere-world-table.md")
    n = a.grid
    grid = os.path.join(work, "grid.csv")
    with open(grid, "w") as f:
        f.write("x,y\n")
        for i in range(n):
            for j in range(n):
                f.write(f"{-7 + 14 * i / (n - 1)!r},{-7 + 14 * j / (n - 1)!r}\n")
    rows = []
    for name, label in MODELS:
        cert = os.path.join(work, f"{name}.cert.json")
        if not (a.reuse and os.path.exists(cert)):
            run([a.binary, "certify", "--model", f"models/{name}.safetensors", "--property",
                 "examples/room_pillars.property.yaml", "--quiet", "--json", cert])
        c = json.load(open(cert))
        if c["verdict"] != "certified":
            sys.exit(f"sphere-world-table: {name}: verdict {c['verdict']}")
        plan = os.path.join(work, f"{name}.plan.json")
        if not (a.reuse and os.path.exists(plan)):
            run([a.binary, "plan", "--certificate", cert, "--starts", grid, "--goals", grid, "--skip-outside",
                 "--samples", str(a.samples), "--json", plan])
        p = json.load(open(plan))
        ratios = [q["path_to_geodesic"] for q in p["pairs"]
                  if q.get("path_to_geodesic") is not None and q["start"] != q["goal"]]
        props = c["properties"]
        sw = props.get("sphere_world")
        disks = len(sw["disks"]) if sw else 0
        cov = props["coverage"]["proved"]
        log = [json.loads(line) for line in open(os.path.join(ROOT, f"models/{name}.log.jsonl")) if line.strip()]
        row = {
            "label": label,
            "certified": (f"R >= {math.floor(c['radius'] * 1e4) / 1e4:.4f}, {disks} disks" if disks
                          else f"r >= {math.floor(c['radius'] * 1e4) / 1e4:.4f}"),
            "coverage": (cov["lower"], cov["upper"]),
            "kappa": props["stability"]["kappa"]["upper_bound"],
            "speed": props["velocity"]["upper_bound_world"],
            "points": len({tuple(q["start"]) for q in p["pairs"]}),
            "pairs": len(ratios),
            "median": statistics.median(ratios),
            "p95": percentile(ratios, 0.95),
            "worst": max(ratios),
            "outside": p["summary"].get("samples_outside_safe_set"),
            "train": log[-1]["seconds"],
            "epochs": log[-1]["epoch"],
        }
        for k in ("kappa", "speed", "median", "p95", "worst", "train"):
            if not math.isfinite(row[k]):
                sys.exit(f"sphere-world-table: {name}: {k} is not finite")
        rows.append(row)
    lines = [
        "<!-- written by scripts/sphere-world-table.py; do not edit -->",
        f"Room with pillars (`examples/room_pillars.*`), each model certified with its property file; all pairs "
        f"(start != goal) of the points of a {n} x {n} grid over [-7, 7]^2 proved in X' "
        f"(`plan --certificate C --starts grid.csv --goals grid.csv --skip-outside --samples {a.samples}`); "
        "path / geodesic: the planned path's length over the shortest path inside the safe set; training: the "
        "training loop's clock at the last epoch of `models/M.log.jsonl`.",
        "",
        "| model | certified | coverage (proved) | kappa (certified) | speed at lambda = 1 (certified) "
        "| points, pairs | path / geodesic: median, 95th pct, worst | training |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['label']} | {r['certified']} | [{math.floor(r['coverage'][0] * 1e6) / 1e6:.6f}, "
            f"{math.ceil(r['coverage'][1] * 1e6) / 1e6:.6f}] "
            f"| <= {math.ceil(r['kappa'] * 10) / 10:.1f} | <= {math.ceil(r['speed'] * 100) / 100:.2f} m/s | {r['points']}, {r['pairs']} "
            f"| {r['median']:.3f}, {r['p95']:.3f}, {r['worst']:.2f} | {r['train']:.0f} s ({r['epochs']} epochs) |")
    text = "\n".join(lines) + "\n"
    with open(a.out, "w") as f:
        f.write(text)
    print(text, end="")


if __name__ == "__main__":
    main()
