#!/usr/bin/env python3
"""What limits a single-ball certificate on a map of one's own (issue 27).

X' = g^{-1}(B(c, r)) is a sublevel set of |g - c|, and the model is trained
so that V = |g - c|^2 / 4 follows the cost-to-go from the goal. If the fit
were exact, X' would be the sublevel set {cost < cost(b)} of the boundary
point b nearest to the goal in cost-to-go: a boundary point at geodesic cost
d caps the coverage at area{cost < d} / area. This script computes that cap
by sampling, for the witness b of a certificate (certify's JSON,
`r_hi_witness` / the boundary point that attains the radius) and for the
boundary point nearest to the goal, so that one can tell whether the labels
(the cost-to-go's level sets meet the walls early) or the fit limit X'.

    python3 scripts/own-map-coverage-bound.py --map office.wkt --goal 3,6 [--certificate C.json]

Geodesic costs are exact shortest paths in the polygon (visibility graph over
the rings' vertices, Dijkstra), evaluated at uniform samples (seeded).
"""

import argparse
import heapq
import json
import math
import random
import re
import sys


def wkt_rings(wkt):
    return [[tuple(float(v) for v in p.split()) for p in body.split(",")]
            for body in re.findall(r"\(([^()]*)\)", wkt)]


def inside(rings, x, y):
    """Even-odd over every ring (outer and holes)."""
    c = False
    for r in rings:
        for (ax, ay), (bx, by) in zip(r, r[1:]):
            if (ay > y) != (by > y) and x < ax + (y - ay) * (bx - ax) / (by - ay):
                c = not c
    return c


def cross(ox, oy, ax, ay, bx, by):
    return (ax - ox) * (by - oy) - (ay - oy) * (bx - ox)


def proper_cross(p, q, a, b):
    d1 = cross(a[0], a[1], b[0], b[1], p[0], p[1])
    d2 = cross(a[0], a[1], b[0], b[1], q[0], q[1])
    d3 = cross(p[0], p[1], q[0], q[1], a[0], a[1])
    d4 = cross(p[0], p[1], q[0], q[1], b[0], b[1])
    e = 1e-12
    return ((d1 > e and d2 < -e) or (d1 < -e and d2 > e)) and ((d3 > e and d4 < -e) or (d3 < -e and d4 > e))


class Polygon:
    def __init__(self, wkt):
        self.rings = wkt_rings(wkt)
        self.edges = [(a, b) for r in self.rings for a, b in zip(r, r[1:])]
        self.vertices = sorted({p for r in self.rings for p in r[:-1]})
        xs = [p[0] for p in self.vertices]
        ys = [p[1] for p in self.vertices]
        self.lo, self.hi = (min(xs), min(ys)), (max(xs), max(ys))

    def visible(self, p, q):
        """The segment p-q lies in the closed polygon: it crosses no edge
        properly, and points along it (at 1/4, 1/2, 3/4) are inside or on an
        edge (a segment may run through a corner or along a wall)."""
        for a, b in self.edges:
            if proper_cross(p, q, a, b):
                return False
        for t in (0.25, 0.5, 0.75):
            m = (p[0] + t * (q[0] - p[0]), p[1] + t * (q[1] - p[1]))
            if not inside(self.rings, m[0], m[1]) and not self.on_edge(m):
                return False
        return True

    def on_edge(self, m, tol=1e-9):
        for a, b in self.edges:
            if abs(cross(a[0], a[1], b[0], b[1], m[0], m[1])) <= tol * (1 + math.dist(a, b)) and \
                    min(a[0], b[0]) - tol <= m[0] <= max(a[0], b[0]) + tol and \
                    min(a[1], b[1]) - tol <= m[1] <= max(a[1], b[1]) + tol:
                return True
        return False


def geodesic_field(poly, goal):
    """Dijkstra from the goal over goal + vertices; returns (nodes, dist)."""
    nodes = [goal] + poly.vertices
    dist = [math.inf] * len(nodes)
    dist[0] = 0.0
    heap = [(0.0, 0)]
    while heap:
        d, i = heapq.heappop(heap)
        if d > dist[i]:
            continue
        for j in range(len(nodes)):
            if j != i and d + math.dist(nodes[i], nodes[j]) < dist[j] and poly.visible(nodes[i], nodes[j]):
                dist[j] = d + math.dist(nodes[i], nodes[j])
                heapq.heappush(heap, (dist[j], j))
    return nodes, dist


def cost(poly, nodes, dist, p):
    best = math.inf
    for order in sorted(range(len(nodes)), key=lambda i: dist[i] + math.dist(nodes[i], p)):
        c = dist[order] + math.dist(nodes[order], p)
        if c >= best:
            break
        if poly.visible(nodes[order], p):
            best = c
            break
    return best


def boundary_points(poly, step):
    out = []
    for a, b in poly.edges:
        n = max(1, int(math.ceil(math.dist(a, b) / step)))
        for k in range(n):
            t = k / n
            out.append((a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])))
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--map", required=True, help="WKT file (POLYGON / MULTIPOLYGON)")
    ap.add_argument("--goal", required=True, help="X,Y")
    ap.add_argument("--certificate", help="certify --json output: its radius witness is evaluated too")
    ap.add_argument("--samples", type=int, default=20000)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--boundary-step", type=float, default=0.05)
    a = ap.parse_args()
    poly = Polygon(open(a.map).read())
    goal = tuple(float(v) for v in a.goal.split(","))
    nodes, dist = geodesic_field(poly, goal)
    rng = random.Random(a.seed)
    costs = []
    while len(costs) < a.samples:
        p = (rng.uniform(poly.lo[0], poly.hi[0]), rng.uniform(poly.lo[1], poly.hi[1]))
        if inside(poly.rings, *p):
            costs.append(cost(poly, nodes, dist, p))
    costs.sort()
    cmax = costs[-1]

    def fraction_below(d):
        lo, hi = 0, len(costs)
        while lo < hi:
            m = (lo + hi) // 2
            if costs[m] < d:
                lo = m + 1
            else:
                hi = m
        return lo / len(costs)

    bpts = boundary_points(poly, a.boundary_step)
    bcost = [(cost(poly, nodes, dist, p), p) for p in bpts]
    nearest = min(bcost)
    report = {"map": a.map, "goal": goal, "samples": a.samples, "cost_max": cmax,
              "nearest_boundary": {"point": nearest[1], "cost": nearest[0],
                                   "coverage_cap": fraction_below(nearest[0])}}
    if a.certificate:
        cert = json.load(open(a.certificate))
        w = find_witness(cert)
        if w is not None:
            c = cost(poly, nodes, dist, tuple(w))
            report["certificate_witness"] = {"point": w, "cost": c, "normalised_cost": c / cmax,
                                             "fraction_of_map_below": fraction_below(c)}
    # The cap as a function of the cost level, for reading off.
    report["fraction_below"] = {"%.2f" % q: fraction_below(q * cmax) for q in (0.1, 0.2, 0.3, 0.5, 0.7, 0.9)}
    json.dump(report, sys.stdout, indent=1)
    print()


def find_witness(cert):
    """The boundary point that attains the certified radius:
    properties.boundary_clearance.witness.x_world of certify's JSON."""
    w = cert.get("properties", {}).get("boundary_clearance", {}).get("witness", {})
    return w.get("x_world")


if __name__ == "__main__":
    main()
