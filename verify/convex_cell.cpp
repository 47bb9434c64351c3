#include <diffeocert/verify/convex_cell.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>

#include <diffeocert/geometry/predicates.h>
#include <diffeocert/verify/rounding.h>

namespace diffeocert::verify {

namespace {

constexpr double u = kUnitRoundoff;

// True if p lies in the convex hull of the strictly convex CCW polygon `hull`
// (exact predicates).
bool InHull(const std::vector<Eigen::Vector2d>& hull, const Eigen::Vector2d& p) {
  const size_t n = hull.size();
  if (n == 0) return false;
  if (n == 1) return hull[0] == p;
  if (n == 2) {
    if (geometry::Orientation(hull[0], hull[1], p) != 0) return false;
    const Eigen::Vector2d lo = hull[0].cwiseMin(hull[1]), hi = hull[0].cwiseMax(hull[1]);
    return (p.array() >= lo.array()).all() && (p.array() <= hi.array()).all();
  }
  for (size_t i = 0; i < n; ++i)
    if (geometry::Orientation(hull[i], hull[(i + 1) % n], p) < 0) return false;
  return true;
}

}  // namespace

Evaluated Evaluate(const AffineFunction2& f, const Eigen::Vector2d& x) {
  const double dx = x.x() - f.origin.x(), dy = x.y() - f.origin.y();
  const double gx = f.gradient.x() * dx, gy = f.gradient.y() * dy;
  Evaluated e;
  e.value = f.value + gx + gy;
  // Differences (relative u each), products and two sums: gamma_4 of the magnitudes.
  e.error = RoundUp(Gamma(4) * (std::abs(f.value) + std::abs(gx) + std::abs(gy)), 4) +
            std::numeric_limits<double>::denorm_min() * 8;
  return e;
}

std::pair<double, double> RangeOver(const AffineFunction2& f, const ConvexCell& cell) {
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (const auto& v : cell.vertices) {
    const Evaluated e = Evaluate(f, v);
    // Rounding of value -/+ error: absorbed by one more relative u each way.
    lo = std::min(lo, (e.value - e.error) - u * (std::abs(e.value) + e.error));
    hi = std::max(hi, (e.value + e.error) + u * (std::abs(e.value) + e.error));
  }
  const double slack = RoundUp(f.gradient.norm() * cell.inflation, 4);
  return {lo - slack - u * std::abs(lo - slack), hi + slack + u * std::abs(hi + slack)};
}

double RadiusAbout(const ConvexCell& cell, const Eigen::Vector2d& origin) {
  double r = 0;
  for (const auto& v : cell.vertices) r = std::max(r, (v - origin).norm());
  return RoundUp(r + 2 * u * (origin.norm() + r) + cell.inflation, 4);
}

std::vector<Eigen::Vector2d> ConvexPosition(std::vector<Eigen::Vector2d> v) {
  // Drop exact repeats of the previous vertex (cyclically).
  std::vector<Eigen::Vector2d> w;
  w.reserve(v.size());
  for (const auto& p : v)
    if (w.empty() || p != w.back()) w.push_back(p);
  while (w.size() > 1 && w.front() == w.back()) w.pop_back();
  if (w.size() <= 2) return w;
  // Remove vertices that are not strict left turns, until none is left; the
  // removed ones must lie in the hull of what remains (else: exact hull).
  std::vector<Eigen::Vector2d> removed;
  bool changed = true;
  while (changed && w.size() > 2) {
    changed = false;
    for (size_t i = 0; i < w.size() && w.size() > 2;) {
      const size_t n = w.size();
      const auto& a = w[(i + n - 1) % n];
      const auto& c = w[(i + 1) % n];
      if (geometry::Orientation(a, w[i], c) <= 0) {
        removed.push_back(w[i]);
        w.erase(w.begin() + static_cast<std::ptrdiff_t>(i));
        changed = true;
      } else {
        ++i;
      }
    }
  }
  // All left turns make a convex polygon only if it winds once: the signs of
  // the edges' x (and y) components change at most twice around it (exact).
  auto winds_once = [&] {
    for (int axis = 0; axis < 2; ++axis) {
      int changes = 0, last = 0;
      for (size_t i = 0; i <= w.size(); ++i) {
        const double d = w[(i + 1) % w.size()](axis) - w[i % w.size()](axis);
        const int sgn = d > 0 ? 1 : d < 0 ? -1 : 0;
        if (sgn != 0) {
          if (last != 0 && sgn != last) ++changes;
          last = sgn;
        }
      }
      if (changes > 2) return false;
    }
    return true;
  };
  bool ok = w.size() < 3 || winds_once();
  for (const auto& p : removed) ok = ok && InHull(w, p);
  if (!ok) {
    std::vector<Eigen::Vector2d> all = w;
    all.insert(all.end(), removed.begin(), removed.end());
    std::vector<Eigen::Vector2d> hull = geometry::ConvexHull(all);
    if (hull.empty()) hull.push_back(all.front());
    return hull;
  }
  return w;
}

CellSplit SplitCell(const ConvexCell& cell, const AffineFunction2& f) {
  const auto& V = cell.vertices;
  const size_t n = V.size();
  std::vector<Evaluated> e(n);
  std::vector<int> side(n);  // +1 certainly > 0, -1 certainly < 0, 0 undecided (goes to both sides)
  bool any_pos = false, any_neg = false;
  for (size_t i = 0; i < n; ++i) {
    e[i] = Evaluate(f, V[i]);
    side[i] = e[i].value > e[i].error ? 1 : e[i].value < -e[i].error ? -1 : 0;
    any_pos |= side[i] >= 0;
    any_neg |= side[i] <= 0;
  }
  CellSplit out;
  if (!any_neg) {  // f > 0 at every vertex, so on the whole polygon
    out.nonnegative = cell;
    return out;
  }
  if (!any_pos) {
    out.nonpositive = cell;
    return out;
  }
  // Walk the boundary once per side. A vertex of the exact part (parent ∩
  // {f >= 0} for side +1) is a parent vertex with f >= 0 (kept: side >= 0), a
  // crossing of an edge whose ends have certainly opposite signs (computed,
  // within eps of the exact one), or a crossing of an edge from an undecided
  // vertex z to a vertex w of the other side, within dist(z) of z (or w is
  // kept as well when that distance would be large).
  double eps = 0;
  auto build = [&](int keep) {
    std::vector<Eigen::Vector2d> out_v;
    for (size_t i = 0; i < n; ++i) {
      const size_t j = (i + 1) % n;
      const int si = keep * side[i], sj = keep * side[j];
      if (si >= 0) out_v.push_back(V[i]);
      if (n == 1) break;
      const Eigen::Vector2d d = V[j] - V[i];
      const double len = d.norm();
      if ((si > 0 && sj < 0) || (si < 0 && sj > 0)) {
        const double A = std::abs(e[i].value), B = std::abs(e[j].value);
        const double t = A / (A + B);
        out_v.push_back(V[i] + t * d);
        // |t - t_exact| <= (ea + eb) / (A + B - ea - eb); the point's own roundings.
        const double dt = (e[i].error + e[j].error) / RoundDown(A + B - e[i].error - e[j].error, 4);
        eps = std::max(eps, RoundUp(dt * len + 4 * u * (V[i].norm() + len) + 2 * u * len, 6));
      } else if ((si == 0 && sj < 0) || (si < 0 && sj == 0)) {
        const size_t z = si == 0 ? i : j, w = si == 0 ? j : i;
        const double margin = std::abs(e[w].value) - e[w].error;  // > 0: w certainly on the other side
        const double dist = RoundUp(len * 2 * e[z].error / RoundDown(margin, 4), 6);
        const double cap = std::max(1e-13 * (V[z].norm() + len), cell.inflation);
        if (dist <= cap) {
          eps = std::max(eps, dist);
        } else {
          // Keep w too: the whole edge then belongs to this side. In walk
          // order it sits between V[i] and V[j] either way.
          out_v.push_back(V[w]);
        }
      }
    }
    return ConvexPosition(std::move(out_v));
  };
  std::vector<Eigen::Vector2d> pos = build(1), neg = build(-1);
  const double inflation = RoundUp(cell.inflation + eps, 2);
  if (!pos.empty()) out.nonnegative = ConvexCell{std::move(pos), inflation};
  if (!neg.empty()) out.nonpositive = ConvexCell{std::move(neg), inflation};
  return out;
}

bool JointlyFeasible(const ConvexCell& cell, const std::vector<std::pair<AffineFunction2, double>>& constraints) {
  return JointlyFeasible(cell, constraints.data(), constraints.size());
}

bool JointlyFeasible(const ConvexCell& cell, const std::pair<AffineFunction2, double>* constraints, size_t k) {
  // a_i(x) = f_i(x) - t_i - |grad_i| inflation on the vertices: the inflated
  // cell has a point with every f_i <= t_i only if conv(vertices) has one with
  // every a_i <= 0; none exists if some sum_i l_i a_i > 0 on every vertex (an
  // affine function is smallest at a vertex of the polygon).
  const size_t n = cell.vertices.size();
  if (k == 0 || n == 0) return n > 0;
  // Scratch per thread: the region enumeration calls this for every pair of
  // a cell's ambiguous units (~300,000 times for the shipped model).
  thread_local std::vector<Evaluated> a_flat;
  thread_local std::vector<double> scale, l;
  thread_local std::vector<int> c;
  a_flat.assign(k * n, Evaluated{});
  scale.assign(k, 0.0);
  auto a = [&](size_t i, size_t v) -> Evaluated& { return a_flat[i * n + v]; };
  for (size_t i = 0; i < k; ++i) {
    const auto& [f, t] = constraints[i];
    const double shift = RoundUp(t + f.gradient.norm() * cell.inflation, 4);
    for (size_t v = 0; v < n; ++v) {
      Evaluated e = Evaluate(f, cell.vertices[v]);
      e.value -= shift;
      e.error = RoundUp(e.error + u * (std::abs(e.value) + shift), 2);
      a(i, v) = e;
      scale[i] = std::max(scale[i], std::abs(e.value));
    }
    if (!(scale[i] > 0)) return true;
  }
  // A point that (approximately) satisfies every constraint settles it: the
  // answer "feasible" is always sound. Vertices, then edge midpoints.
  auto satisfies = [&](const Eigen::Vector2d& p) {
    for (size_t i = 0; i < k; ++i) {
      const auto& [f, t] = constraints[i];
      if (Evaluate(f, p).value > t) return false;
    }
    return true;
  };
  for (size_t v = 0; v < n; ++v) {
    if (satisfies(cell.vertices[v])) return true;
    if (n > 1 && satisfies(0.5 * (cell.vertices[v] + cell.vertices[(v + 1) % n]))) return true;
  }
  auto proves = [&](const std::vector<double>& weights) {
    for (size_t v = 0; v < n; ++v) {
      double s = 0, err = 0;
      for (size_t i = 0; i < k; ++i) {
        const double w = weights[i] / scale[i];
        s += w * a(i, v).value;
        err += w * a(i, v).error + Gamma(static_cast<int>(k) + 2) * w * std::abs(a(i, v).value);
      }
      if (!(s > RoundUp(err, 2))) return false;
    }
    return true;
  };
  // Weights on a grid of the simplex (the certificate need not be optimal).
  const int steps = k <= 2 ? 64 : k == 3 ? 24 : 8;
  c.assign(k, 0);
  l.assign(k, 0.0);
  auto search = [&](auto& self, size_t i, int left) -> bool {
    if (i + 1 == k) {
      c[i] = left;
      for (size_t q = 0; q < k; ++q) l[q] = static_cast<double>(c[q]) / steps;
      return proves(l);
    }
    for (int x = 0; x <= left; ++x) {
      c[i] = x;
      if (self(self, i + 1, left - x)) return true;
    }
    return false;
  };
  return !search(search, 0, steps);
}

}  // namespace diffeocert::verify
