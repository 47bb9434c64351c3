#!/usr/bin/env python3
"""Dense sampling of a sphere-world model with `diffeocert eval` (independent of the
trainer's own sampling): every hole ring against the disk whose hole_world it contains,
the outer ring against the disks' extent, and a grid estimate of the coverage of Z.
Not a proof (`certify` proves).
  python3 scripts/check-sphere-world-margins.py MODEL SAFE_SET.geojson GOAL_X,GOAL_Y [--spacing 0.001] [--bin B]"""
import argparse, json, math, struct, subprocess, sys

ap = argparse.ArgumentParser()
ap.add_argument("model"); ap.add_argument("safe_set"); ap.add_argument("goal")
ap.add_argument("--spacing", type=float, default=0.001); ap.add_argument("--grid", type=float, default=0.05)
ap.add_argument("--bin", default="build/cli/diffeocert")
a = ap.parse_args()

raw = open(a.model, "rb").read()
n = struct.unpack("<Q", raw[:8])[0]
meta = json.loads(raw[8:8 + n])["__metadata__"]
disks = json.loads(meta["sphere_world"])["disks"]
rings = json.load(open(a.safe_set))["features"][0]["geometry"]["coordinates"]
rings = [r[:-1] if r[0] == r[-1] else r for r in rings]

def inside(p, ring):  # even-odd rule (strictly inside: hole points are far from the ring)
    x, y = p; c = False
    for i in range(len(ring)):
        (x1, y1), (x2, y2) = ring[i], ring[(i + 1) % len(ring)]
        if (y1 > y) != (y2 > y) and x < x1 + (y - y1) * (x2 - x1) / (y2 - y1): c = not c
    return c

def dense(ring):
    out = []
    for i in range(len(ring)):
        (x1, y1), (x2, y2) = ring[i], ring[(i + 1) % len(ring)]
        k = max(1, math.ceil(math.hypot(x2 - x1, y2 - y1) / a.spacing))
        out += [(x1 + (x2 - x1) * s / k, y1 + (y2 - y1) * s / k) for s in range(k)]
    return out

def g(points):
    r = subprocess.run([a.bin, "eval", "--model", a.model, "--points", "-", "--no-jacobian"],
                       input=json.dumps({"points": points}), capture_output=True, text=True, check=True)
    j = json.loads(r.stdout)
    return j["g"]

gx, gy = map(float, a.goal.split(","))
c0 = g([[gx, gy]])[0]
print(f"c_0 = g(goal) = ({c0[0]:.6f}, {c0[1]:.6f})")
outer_min = math.inf
extent = 0
for k, ring in enumerate(rings):
    z = g([list(p) for p in dense(ring)])
    if k == 0:
        outer_min = min(math.hypot(p[0] - c0[0], p[1] - c0[1]) for p in z)
        continue
    d = [d for d in disks if inside(d["hole_world"], ring)]
    assert len(d) == 1, f"hole {k}: {len(d)} disks claim it"
    d = d[0]
    m = max(math.hypot(p[0] - d["center"][0], p[1] - d["center"][1]) for p in z)
    e = math.hypot(d["center"][0] - c0[0], d["center"][1] - c0[1]) + d["radius"]
    extent = max(extent, e)
    print(f"hole {k} (hole_world {d['hole_world']}): rho {d['radius']:.6f}, max |g - c| over {len(z)} ring points "
          f"{m:.6f}, margin {d['radius'] - m:.6f}; |c - c_0| + rho = {e:.4f}")
print(f"outer ring: min |g - c_0| {outer_min:.6f}; ball margin (min - largest disk extent) {outer_min - extent:.4f}")
gap = min((math.hypot(p["center"][0] - q["center"][0], p["center"][1] - q["center"][1]) - p["radius"] - q["radius"])
          for i, p in enumerate(disks) for q in disks[i + 1:])
print(f"smallest gap between disks {gap:.4f}")
xs = [min(p[0] for p in rings[0]), max(p[0] for p in rings[0])]
ys = [min(p[1] for p in rings[0]), max(p[1] for p in rings[0])]
grid = []
y = ys[0] + a.grid / 2
while y < ys[1]:
    x = xs[0] + a.grid / 2
    while x < xs[1]:
        if inside((x, y), rings[0]) and not any(inside((x, y), r) for r in rings[1:]): grid.append([x, y])
        x += a.grid
    y += a.grid
z = g(grid)
inz = sum(1 for p in z if math.hypot(p[0] - c0[0], p[1] - c0[1]) < outer_min and
          all(math.hypot(p[0] - d["center"][0], p[1] - d["center"][1]) > d["radius"] for d in disks))
print(f"grid ({a.grid} m, {len(grid)} points of the safe set): share mapping into Z (R = outer min) {inz / len(grid):.4f}")
