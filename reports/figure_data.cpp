#include <diffeocert/reports/figure_data.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <optional>

#include <diffeocert/planner/sphere_world_paths.h>
#include <diffeocert/src/error.h>

namespace diffeocert::reports {

namespace {

double Round7(double v) {
  if (!std::isfinite(v)) return v;
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.7g", v);
  return std::strtod(buf, nullptr);
}

nlohmann::json P(const Eigen::Vector2d& p) { return {Round7(p.x()), Round7(p.y())}; }

nlohmann::json Curve(const Eigen::Matrix2Xd& pts) {
  nlohmann::json out = nlohmann::json::array();
  for (Eigen::Index i = 0; i < pts.cols(); ++i) out.push_back(P(pts.col(i)));
  return out;
}

// g(x) for world points (columns).
Eigen::Matrix2Xd Image(const FigureInputs& in, const Eigen::Matrix2Xd& world) {
  PointBatch y;
  in.map->Evaluate(in.normalization.ToModel(Eigen::MatrixXd(world)), &y);
  return y;
}

// World points of g^{-1}(z) (columns).
Eigen::Matrix2Xd Preimage(const FigureInputs& in, const Eigen::Matrix2Xd& z) {
  return in.normalization.ToWorld(in.map->Inverse(z));
}

struct BoundarySamples {
  Eigen::Matrix2Xd world;
  std::vector<double> arc;                   // cumulative arc length over all rings
  std::vector<int> ring_start;               // first sample of each ring
  std::vector<std::pair<int, int>> ring_id;  // (polygon, ring) of each ring, BoundaryEdge's numbering
  double perimeter = 0;
  double witness_arc = -1;
  int witness_index = -1;
};

// ceil(want) as a count in [1, cap]. NaN (inf / inf from lengths that
// overflow, 0 / 0 from a view of one point) is no int: it counts 1.
int CeilCount(double want, int cap) {
  if (!(want > 1)) return 1;
  return want >= cap ? cap : static_cast<int>(std::ceil(want));
}

// Samples every ring by arc length, each vertex included, the witness inserted
// at its place, each ring closed by repeating its first point.
BoundarySamples SampleBoundary(const FigureInputs& in, int target) {
  const std::vector<geometry::BoundaryEdge> edges = in.safe_set->BoundaryEdges();
  double perimeter = 0;
  for (const auto& e : edges) perimeter += (e.b - e.a).norm();
  BoundarySamples s;
  s.perimeter = perimeter;
  std::vector<Eigen::Vector2d> pts;
  double arc = 0;
  for (std::size_t i = 0; i < edges.size(); ++i) {
    const auto& e = edges[i];
    const bool ring_begins = i == 0 || e.polygon != edges[i - 1].polygon || e.ring != edges[i - 1].ring;
    if (ring_begins) {
      s.ring_start.push_back(static_cast<int>(pts.size()));
      s.ring_id.emplace_back(e.polygon, e.ring);
    }
    const double len = (e.b - e.a).norm();
    // (At most target, +1 for rounding: finite counts are as before.)
    const int n = CeilCount(target * len / std::max(perimeter, 1e-300), std::max(1, target) + 1);
    std::vector<double> ts;
    for (int k = 0; k < n; ++k) ts.push_back(static_cast<double>(k) / n);
    const bool has_witness = static_cast<int>(i) == in.witness_edge && in.witness_t >= 0 && in.witness_t <= 1;
    if (has_witness) ts.push_back(in.witness_t);
    std::sort(ts.begin(), ts.end());
    for (double t : ts) {
      if (has_witness && t == in.witness_t && s.witness_index < 0) {
        s.witness_index = static_cast<int>(pts.size());
        s.witness_arc = arc + t * len;
      }
      pts.push_back(e.a + t * (e.b - e.a));
      s.arc.push_back(arc + t * len);
    }
    arc += len;
    const bool ring_ends = i + 1 == edges.size() || edges[i + 1].polygon != e.polygon || edges[i + 1].ring != e.ring;
    if (ring_ends) {  // close the ring: its first vertex again, at the ring's end
      pts.push_back(pts[static_cast<std::size_t>(s.ring_start.back())]);
      s.arc.push_back(arc);
    }
  }
  s.world.resize(2, static_cast<Eigen::Index>(pts.size()));
  for (std::size_t k = 0; k < pts.size(); ++k) s.world.col(static_cast<Eigen::Index>(k)) = pts[k];
  return s;
}

// g^{-1}(center + radius (cos th, sin th)), refined where consecutive points are far apart.
// Chords with an end in `focus` (when given) are refined to `focus_chord`.
Eigen::Matrix2Xd CirclePreimage(const FigureInputs& in, const Eigen::Vector2d& center, double radius, int initial,
                                double chord_limit, int max_points,
                                const std::optional<geometry::Box>& focus = std::nullopt, double focus_chord = 0) {
  std::vector<double> angles(initial);
  for (int k = 0; k < initial; ++k) angles[k] = 2 * M_PI * k / initial;
  auto circle = [&](const std::vector<double>& a) {
    Eigen::Matrix2Xd z(2, static_cast<Eigen::Index>(a.size()));
    for (std::size_t k = 0; k < a.size(); ++k)
      z.col(static_cast<Eigen::Index>(k)) = center + radius * Eigen::Vector2d(std::cos(a[k]), std::sin(a[k]));
    return z;
  };
  Eigen::Matrix2Xd world = Preimage(in, circle(angles));
  for (int round = 0; round < 24; ++round) {
    std::vector<double> mid;
    std::vector<std::size_t> after;
    const std::size_t n = angles.size();
    for (std::size_t k = 0; k < n; ++k) {
      const std::size_t j = (k + 1) % n;
      const Eigen::Vector2d a = world.col(static_cast<Eigen::Index>(k)), b = world.col(static_cast<Eigen::Index>(j));
      auto in_focus = [&](const Eigen::Vector2d& p) {
        return focus && (p.array() >= focus->lo.array()).all() && (p.array() <= focus->hi.array()).all();
      };
      const double limit = in_focus(a) || in_focus(b) ? std::min(chord_limit, focus_chord) : chord_limit;
      if ((b - a).norm() > limit) {
        mid.push_back(0.5 * (angles[k] + (j == 0 ? 2 * M_PI : angles[j])));
        after.push_back(k);
      }
    }
    if (mid.empty() || n + mid.size() > static_cast<std::size_t>(max_points)) break;
    const Eigen::Matrix2Xd extra = Preimage(in, circle(mid));
    std::vector<double> a2;
    Eigen::Matrix2Xd w2(2, static_cast<Eigen::Index>(n + mid.size()));
    std::size_t m = 0, out = 0;
    for (std::size_t k = 0; k < n; ++k) {
      a2.push_back(angles[k]);
      w2.col(static_cast<Eigen::Index>(out++)) = world.col(static_cast<Eigen::Index>(k));
      if (m < after.size() && after[m] == k) {
        a2.push_back(mid[m]);
        w2.col(static_cast<Eigen::Index>(out++)) = extra.col(static_cast<Eigen::Index>(m));
        ++m;
      }
    }
    angles.swap(a2);
    world = w2;
  }
  return world;
}

// g^{-1} of the ball's boundary.
Eigen::Matrix2Xd BallPreimage(const FigureInputs& in, int initial, double chord_limit, int max_points,
                              const std::optional<geometry::Box>& focus = std::nullopt, double focus_chord = 0) {
  return CirclePreimage(in, in.center, in.radius, initial, chord_limit, max_points, focus, focus_chord);
}

Eigen::Matrix2Xd Thin(const Eigen::Matrix2Xd& pts, Eigen::Index max_points) {
  if (pts.cols() <= max_points) return pts;
  const Eigen::Index stride = (pts.cols() + max_points - 1) / max_points;
  Eigen::Matrix2Xd out(2, (pts.cols() + stride - 1) / stride);
  for (Eigen::Index i = 0, k = 0; i < pts.cols(); i += stride) out.col(k++) = pts.col(i);
  return out;
}

}  // namespace

nlohmann::json ComputeFigureData(const FigureInputs& in, const FigureDataOptions& options) {
  DC_THROW_UNLESS(in.map != nullptr && in.safe_set != nullptr && in.map->dim() == 2);
  DC_THROW_UNLESS(options.boundary_samples >= 16 && options.trajectory_samples >= 2);
  nlohmann::json f = nlohmann::json::object();

  // The boundary: its image in z-space and the clearance along it.
  const BoundarySamples b = SampleBoundary(in, options.boundary_samples);
  const Eigen::Matrix2Xd z = Image(in, b.world);
  nlohmann::json rings = nlohmann::json::array();
  for (std::size_t r = 0; r < b.ring_start.size(); ++r) {
    const Eigen::Index from = b.ring_start[r];
    const Eigen::Index to = r + 1 < b.ring_start.size() ? b.ring_start[r + 1] : z.cols();
    rings.push_back(Curve(z.middleCols(from, to - from)));
  }
  f["boundary_image_z"] = rings;
  nlohmann::json arc = nlohmann::json::array(), dist = nlohmann::json::array();
  std::vector<double> d(static_cast<std::size_t>(z.cols()));
  for (Eigen::Index i = 0; i < z.cols(); ++i) {
    d[static_cast<std::size_t>(i)] = (z.col(i) - in.center).norm();
    arc.push_back(Round7(b.arc[static_cast<std::size_t>(i)]));
    dist.push_back(Round7(d[static_cast<std::size_t>(i)]));
  }
  nlohmann::json profile = {{"arc_length", arc},
                            {"distance", dist},
                            {"ring_start", b.ring_start},
                            {"perimeter", Round7(b.perimeter)},
                            {"radius", in.radius}};
  if (b.witness_index >= 0) {
    profile["witness"] = {{"arc_length", Round7(b.witness_arc)}, {"distance", Round7(d[b.witness_index])}};
    f["witness_z"] = P(z.col(b.witness_index));
  }
  f["clearance_profile"] = profile;

  // The sphere world: each disk's ring (its image must stay inside the disk)
  // and g^{-1} of the disk's boundary, a hole of X' around the safe set's hole.
  const bool sphere = !in.sphere_world.empty();
  DC_THROW_UNLESS(in.sphere_holes.size() == in.sphere_world.disks.size());
  if (sphere) {
    const geometry::Box box = in.safe_set->BoundingBox();
    const double size = std::max(box.hi.x() - box.lo.x(), box.hi.y() - box.lo.y());
    nlohmann::json disks = nlohmann::json::array();
    for (std::size_t i = 0; i < in.sphere_world.disks.size(); ++i) {
      const SphereWorldDisk& disk = in.sphere_world.disks[i];
      const verify::HoleRef& hole = in.sphere_holes[i];
      nlohmann::json entry = {{"disk", static_cast<int>(i)}, {"ring", nullptr}, {"ring_max_sampled", nullptr}};
      for (std::size_t r = 0; r < b.ring_id.size(); ++r) {
        if (b.ring_id[r] != std::pair<int, int>{hole.polygon, hole.hole + 1}) continue;
        const Eigen::Index from = b.ring_start[r];
        const Eigen::Index to = r + 1 < b.ring_start.size() ? b.ring_start[r + 1] : z.cols();
        double max = 0;
        for (Eigen::Index k = from; k < to; ++k) max = std::max(max, (z.col(k) - disk.center).norm());
        entry["ring"] = static_cast<int>(r);
        entry["ring_max_sampled"] = Round7(max);
      }
      entry["preimage_world"] =
          std::isfinite(disk.radius) && disk.radius > 0
              ? Curve(Thin(CirclePreimage(in, disk.center, disk.radius, 256, 2e-3 * size, 8192), 2048))
              : nlohmann::json::array();
      disks.push_back(entry);
    }
    f["sphere_world"] = {{"disks", disks}};
  }

  if (!(in.radius > 0)) return f;

  // Planner paths: straight z-lines from starts on the ball to each goal, pulled back by g^{-1}.
  struct Goal {
    std::string label;
    Eigen::Vector2d world, z;
  };
  std::vector<Goal> goals;
  if (in.training_goal_world)
    goals.push_back({"training goal", *in.training_goal_world, in.center});
  else
    goals.push_back({"g^-1(c)", Preimage(in, in.center).col(0), in.center});
  for (const auto& g : in.extra_goals_world) goals.push_back({"unseen goal", g, Image(in, g).col(0)});
  const int K = options.trajectory_starts, S = options.trajectory_samples;
  if (K > 0) {
    std::vector<Eigen::Vector2d> starts;
    for (int k = 0; k < K; ++k) {
      const double th = 2 * M_PI * (k + 0.25) / K;
      starts.push_back(in.center + options.start_fraction * in.radius * Eigen::Vector2d(std::cos(th), std::sin(th)));
    }
    // A sphere world: the shortest z-paths among its disks (a straight z-line
    // may cross a disk, and its preimage a hole), when the disks allow them.
    std::optional<SphereWorldGraph> graph;
    std::string z_paths = "straight";
    if (sphere) {
      try {
        graph.emplace(SphereWorldSet{in.center, in.radius, in.sphere_world});
        z_paths = "shortest among the disks";
      } catch (const Error& e) {
        z_paths = std::string("straight (no shortest paths: ") + e.what() + ")";
      }
    }
    std::vector<std::optional<SphereWorldGraph::GoalTree>> trees(goals.size());
    if (graph)
      for (std::size_t k = 0; k < goals.size(); ++k)
        if (graph->Inadmissible(goals[k].z).empty()) trees[k] = graph->TreeTo(goals[k].z);
    // Each path is z(s) = z0 + s (z* - z0), s in [0, 1] (or the z-path at arc
    // length s L). A strongly distorting g
    // maps a short step in z onto a long way round an obstacle, so samples are
    // added wherever two consecutive points are far apart in the world (else the
    // drawn chord would cut through the obstacle the path goes around).
    struct Path {
      const Goal* goal;
      Eigen::Vector2d z0;
      std::vector<double> s;
      std::vector<Eigen::Vector2d> x;
      std::optional<ZPath> zpath;
      Eigen::Vector2d At(double t) const {
        return zpath ? zpath->At(t * zpath->length) : Eigen::Vector2d(z0 + t * (goal->z - z0));
      }
    };
    std::vector<Path> paths;
    for (std::size_t k = 0; k < goals.size(); ++k)
      for (const auto& z0 : starts) {
        Path p{&goals[k], z0, {}, {}, std::nullopt};
        if (trees[k] && graph->Inadmissible(z0).empty()) p.zpath = trees[k]->PathFrom(z0);
        for (int j = 0; j < S; ++j) p.s.push_back(static_cast<double>(j) / (S - 1));
        paths.push_back(p);
      }
    double max_residual = 0;
    auto pull_back = [&](const std::vector<std::pair<std::size_t, double>>& where) {
      Eigen::Matrix2Xd zs(2, static_cast<Eigen::Index>(where.size()));
      for (std::size_t i = 0; i < where.size(); ++i) {
        const Path& p = paths[where[i].first];
        zs.col(static_cast<Eigen::Index>(i)) = p.At(where[i].second);
      }
      InverseStats stats;
      const Eigen::Matrix2Xd xs = in.normalization.ToWorld(in.map->Inverse(zs, {}, &stats));
      max_residual = std::max(max_residual, stats.max_relative_residual);
      return xs;
    };
    {
      std::vector<std::pair<std::size_t, double>> all;
      for (std::size_t i = 0; i < paths.size(); ++i)
        for (double s : paths[i].s) all.emplace_back(i, s);
      const Eigen::Matrix2Xd xs = pull_back(all);
      for (std::size_t k = 0; k < all.size(); ++k)
        paths[all[k].first].x.push_back(xs.col(static_cast<Eigen::Index>(k)));
    }
    const geometry::Box box = in.safe_set->BoundingBox();
    const double chord = 5e-3 * std::max(box.hi.x() - box.lo.x(), box.hi.y() - box.lo.y());
    for (int round = 0; round < 16; ++round) {
      std::vector<std::pair<std::size_t, double>> mids;
      for (std::size_t i = 0; i < paths.size(); ++i) {
        const Path& p = paths[i];
        if (p.s.size() >= static_cast<std::size_t>(options.max_trajectory_samples)) continue;
        for (std::size_t k = 0; k + 1 < p.s.size(); ++k)
          if ((p.x[k + 1] - p.x[k]).norm() > chord) mids.emplace_back(i, 0.5 * (p.s[k] + p.s[k + 1]));
      }
      if (mids.empty()) break;
      const Eigen::Matrix2Xd xs = pull_back(mids);
      for (std::size_t m = 0; m < mids.size(); ++m) {
        Path& p = paths[mids[m].first];
        const auto at = std::lower_bound(p.s.begin(), p.s.end(), mids[m].second);
        const auto k = at - p.s.begin();
        p.s.insert(at, mids[m].second);
        p.x.insert(p.x.begin() + k, xs.col(static_cast<Eigen::Index>(m)));
      }
    }
    nlohmann::json list = nlohmann::json::array();
    for (const Path& p : paths) {
      const Goal& g = *p.goal;
      nlohmann::json xw = nlohmann::json::array(), zz = nlohmann::json::array();
      int outside = 0;
      for (std::size_t k = 0; k < p.s.size(); ++k) {
        xw.push_back(P(p.x[k]));
        outside += !in.safe_set->ContainsInterior(p.x[k]);
      }
      // z(s) is a straight segment: its two ends draw it; a z-path its
      // segments' ends and its arcs every 3 degrees at most.
      zz.push_back(P(p.z0));
      if (p.zpath)
        for (const ZPathPiece& piece : p.zpath->pieces) {
          const int n = piece.arc ? CeilCount(std::fabs(piece.sweep) / (M_PI / 60), 720) : 1;
          for (int k = 1; k < n; ++k) {
            const double a = piece.angle0 + piece.sweep * k / n;
            zz.push_back(P(piece.center + piece.radius * Eigen::Vector2d(std::cos(a), std::sin(a))));
          }
          zz.push_back(P(piece.to));
        }
      if (!p.zpath || p.zpath->pieces.empty()) zz.push_back(P(g.z));
      nlohmann::json t = {{"goal", g.label},
                          {"goal_world", P(g.world)},
                          {"goal_z", P(g.z)},
                          {"goal_inside_ball", (g.z - in.center).norm() < in.radius},
                          {"start_world", P(p.x.front())},
                          {"x_world", xw},
                          {"z", zz},
                          {"samples_outside_safe_set", outside}};
      if (sphere) {
        t["z_path"] = p.zpath ? "shortest among the disks" : "straight";
        t["z_path_length"] = p.zpath ? nlohmann::json(Round7(p.zpath->length)) : nlohmann::json(nullptr);
      }
      list.push_back(t);
    }
    f["trajectories"] = list;
    f["trajectories_max_inverse_residual"] = max_residual;
    if (sphere) f["sphere_world"]["z_paths"] = z_paths;
  }

  // g^{-1} of the ball's boundary, when the coverage polygon is not there to draw X'.
  Eigen::Matrix2Xd ball;
  if (in.draw_ball_preimage || in.violated) {
    const geometry::Box box = in.safe_set->BoundingBox();
    const double size = std::max(box.hi.x() - box.lo.x(), box.hi.y() - box.lo.y());
    ball = BallPreimage(in, options.ball_preimage_points, 4e-3 * size, 16384);
    if (in.draw_ball_preimage) f["ball_preimage_world"] = Curve(Thin(ball, 4096));
  }

  // Where g^{-1}(B) leaks out of X_safe. A leak is often a sliver along a wall
  // (a strongly distorting map), so the figure zooms in on its deepest point:
  // the point of g^{-1}(boundary of B) furthest outside the safe set.
  if (in.violated && ball.cols() > 2) {
    const geometry::Box set_box = in.safe_set->BoundingBox();
    const double set_size = std::max(set_box.hi.x() - set_box.lo.x(), set_box.hi.y() - set_box.lo.y());
    auto deepest = [&](const Eigen::Matrix2Xd& curve, double* depth) {
      Eigen::Vector2d at = in.witness_world.value_or(0.5 * (set_box.lo + set_box.hi));
      *depth = 0;
      for (Eigen::Index i = 0; i < curve.cols(); ++i) {
        if (in.safe_set->ContainsInterior(curve.col(i))) continue;
        const double dist = in.safe_set->Locate(curve.col(i)) == geometry::Location::kOnBoundary
                                ? 0
                                : in.safe_set->DistanceToBoundary(curve.col(i));
        if (dist > *depth) *depth = dist, at = curve.col(i);
      }
      return at;
    };
    double depth = 0;
    Eigen::Vector2d focus = deepest(ball, &depth);
    // Zoom: a window a few leak depths wide around the deepest point (the whole set for a big leak).
    auto window = [&](const Eigen::Vector2d& c, double half) {
      return geometry::Box{c - Eigen::Vector2d::Constant(half), c + Eigen::Vector2d::Constant(half)};
    };
    double half = std::max(4 * depth, 2e-3 * set_size);
    const bool zoomed = half < 0.2 * set_size;
    Eigen::Matrix2Xd curve = ball;
    if (zoomed) {
      curve =
          BallPreimage(in, options.ball_preimage_points, 4e-3 * set_size, 32768, window(focus, 3 * half), 4e-3 * half);
      focus = deepest(curve, &depth);
      half = std::max(4 * depth, 2e-3 * set_size);
    }
    geometry::Box view = zoomed ? window(focus, half) : set_box;
    if (!zoomed)
      for (Eigen::Index i = 0; i < ball.cols(); ++i)
        view.lo = view.lo.cwiseMin(ball.col(i)), view.hi = view.hi.cwiseMax(ball.col(i));
    // Raster of the view: cells whose centre is in g^{-1}(B) and outside X_safe.
    const double h = std::max(view.hi.x() - view.lo.x(), view.hi.y() - view.lo.y()) / options.leak_grid;
    const int nx = CeilCount((view.hi.x() - view.lo.x()) / h, options.leak_grid + 1);
    const int ny = CeilCount((view.hi.y() - view.lo.y()) / h, options.leak_grid + 1);
    Eigen::Matrix2Xd centres(2, static_cast<Eigen::Index>(nx) * ny);
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i)
        centres.col(static_cast<Eigen::Index>(j) * nx + i) = view.lo + Eigen::Vector2d((i + 0.5) * h, (j + 0.5) * h);
    const Eigen::Matrix2Xd zc = Image(in, centres);
    nlohmann::json cells = nlohmann::json::array();
    int64_t leaking = 0;
    for (Eigen::Index k = 0; k < centres.cols(); ++k) {
      if ((zc.col(k) - in.center).norm() >= in.radius) continue;
      if (in.safe_set->Locate(centres.col(k)) != geometry::Location::kOutside) continue;  // strictly outside
      ++leaking;
      if (static_cast<int>(cells.size()) < options.max_leak_cells)
        cells.push_back({static_cast<int>(k % nx), static_cast<int>(k / nx)});
    }
    // Runs of the curve outside X_safe, and of the boundary inside the ball, near the view.
    const geometry::Box near{view.lo - (view.hi - view.lo), view.hi + (view.hi - view.lo)};
    auto near_view = [&](const Eigen::Vector2d& p) {
      return (p.array() >= near.lo.array()).all() && (p.array() <= near.hi.array()).all();
    };
    nlohmann::json outside_runs = nlohmann::json::array(), run = nlohmann::json::array(),
                   curve_json = nlohmann::json::array();
    for (Eigen::Index i = 0; i <= curve.cols(); ++i) {
      const Eigen::Vector2d p = curve.col(i % curve.cols());
      if (near_view(p) && i < curve.cols()) curve_json.push_back(P(p));
      const bool out = !in.safe_set->ContainsInterior(p) && near_view(p);
      if (out) run.push_back(P(p));
      if ((!out || i == curve.cols()) && !run.empty()) {
        outside_runs.push_back(run);
        run = nlohmann::json::array();
      }
    }
    nlohmann::json inside = nlohmann::json::array();
    run = nlohmann::json::array();
    for (Eigen::Index i = 0; i < b.world.cols(); ++i) {
      const bool ring_begins = std::find(b.ring_start.begin(), b.ring_start.end(), i) != b.ring_start.end();
      if (ring_begins || d[static_cast<std::size_t>(i)] > in.radius) {
        if (!run.empty()) inside.push_back(run);
        run = nlohmann::json::array();
      }
      if (d[static_cast<std::size_t>(i)] <= in.radius) run.push_back(P(b.world.col(i)));
    }
    if (!run.empty()) inside.push_back(run);
    f["leak"] = {{"x0", Round7(view.lo.x())},
                 {"y0", Round7(view.lo.y())},
                 {"dx", Round7(h)},
                 {"dy", Round7(h)},
                 {"nx", nx},
                 {"ny", ny},
                 {"cells", cells},
                 {"cells_total", leaking},
                 {"area_estimate", Round7(static_cast<double>(leaking) * h * h)},
                 {"deepest_world", P(focus)},
                 {"depth", Round7(depth)},
                 {"view_world", {P(view.lo), P(view.hi)}},
                 {"zoomed", zoomed},
                 {"ball_preimage_outside_world", outside_runs},
                 {"boundary_inside_ball_world", inside},
                 {"ball_preimage_world", curve_json}};
  }
  return f;
}

}  // namespace diffeocert::reports
