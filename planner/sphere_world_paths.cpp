#include <diffeocert/planner/sphere_world_paths.h>

#include <tbb/parallel_for.h>

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <queue>

#include <diffeocert/planner/pair_blocks.h>
#include <diffeocert/src/error.h>
#include <diffeocert/src/parse_number.h>

namespace diffeocert {

namespace {

constexpr double kTwoPi = 6.283185307179586476925286766559;
constexpr double kInf = std::numeric_limits<double>::infinity();

std::string Point(const Eigen::Vector2d& p) {
  return "(" + FormatNumber(p.x(), 10) + ", " + FormatNumber(p.y(), 10) + ")";
}

Eigen::Vector2d Perp(const Eigen::Vector2d& v) { return Eigen::Vector2d(-v.y(), v.x()); }

double AngleOf(const Eigen::Vector2d& p, const Eigen::Vector2d& c) {
  double a = std::atan2(p.y() - c.y(), p.x() - c.x());
  if (a < 0) a += kTwoPi;
  return a;
}

// Counter-clockwise angle from a to b in [0, 2 pi).
double CcwGap(double a, double b) {
  double d = b - a;
  while (d < 0) d += kTwoPi;
  while (d >= kTwoPi) d -= kTwoPi;
  return d;
}

// The two points where the tangents from p touch the circle (c, r), |p - c| > r.
std::array<Eigen::Vector2d, 2> PointTangents(const Eigen::Vector2d& p, const Eigen::Vector2d& c, double r) {
  const Eigen::Vector2d d = p - c;
  const double n = d.norm();
  const Eigen::Vector2d v = d / n;
  const double cos_a = std::min(1.0, r / n), sin_a = std::sqrt(std::max(0.0, 1 - cos_a * cos_a));
  return {c + r * (cos_a * v + sin_a * Perp(v)), c + r * (cos_a * v - sin_a * Perp(v))};
}

}  // namespace

// --------------------------------------------------------------- time laws
const char* PathTimeLawName(PathTimeLaw law) {
  return law == PathTimeLaw::kConstantSpeed ? "constant-speed" : "exponential";
}

PathTimeLaw TimeLawOf(Flow flow) {
  return flow == Flow::kFiniteTime ? PathTimeLaw::kConstantSpeed : PathTimeLaw::kExponential;
}

double PathArcLength(PathTimeLaw law, double length, double lambda, double t) {
  if (law == PathTimeLaw::kConstantSpeed) return std::min(lambda * t, length);
  return -length * std::expm1(-lambda * t);
}

double PathSpeed(PathTimeLaw law, double length, double lambda, double t) {
  if (law == PathTimeLaw::kConstantSpeed) return lambda * t < length ? lambda : 0.0;
  return lambda * length * std::exp(-lambda * t);
}

// ------------------------------------------------------------------- paths
Eigen::Vector2d ZPath::At(double s, size_t* hint, Eigen::Vector2d* tangent) const {
  if (pieces.empty()) {
    if (tangent) tangent->setZero();
    return start;
  }
  s = std::clamp(s, 0.0, length);
  size_t i = hint ? std::min(*hint, pieces.size() - 1) : 0;
  // Cumulative start of piece i: walk from the hint (forwards for increasing s).
  double begin = 0;
  for (size_t k = 0; k < i; ++k) begin += pieces[k].length;
  while (i > 0 && s < begin) {
    --i;
    begin -= pieces[i].length;
  }
  while (i + 1 < pieces.size() && s > begin + pieces[i].length) {
    begin += pieces[i].length;
    ++i;
  }
  if (hint) *hint = i;
  const ZPathPiece& p = pieces[i];
  const double u = p.length > 0 ? std::clamp((s - begin) / p.length, 0.0, 1.0) : 0.0;
  if (!p.arc) {
    if (tangent) *tangent = p.length > 0 ? Eigen::Vector2d((p.to - p.from) / p.length) : Eigen::Vector2d::Zero();
    return u >= 1 ? p.to : Eigen::Vector2d(p.from + u * (p.to - p.from));
  }
  const double a = p.angle0 + u * p.sweep;
  const Eigen::Vector2d radial(std::cos(a), std::sin(a));
  if (tangent) *tangent = (p.sweep >= 0 ? 1.0 : -1.0) * Perp(radial);
  return p.center + p.radius * radial;
}

Eigen::Matrix2Xd ZPath::Sample(const Eigen::VectorXd& arc_lengths) const {
  Eigen::Matrix2Xd out(2, arc_lengths.size());
  size_t hint = 0;
  for (Eigen::Index k = 0; k < arc_lengths.size(); ++k) out.col(k) = At(arc_lengths(k), &hint);
  return out;
}

// ------------------------------------------------------------------- graph
SphereWorldGraph::SphereWorldGraph(const SphereWorldSet& set, const SphereWorldPathOptions& options) : set_(set) {
  const double R = set.ball_radius;
  const Eigen::Vector2d& c0 = set.ball_center;
  if (!(R > 0) || !std::isfinite(R) || !c0.allFinite())
    ThrowDataError("sphere world: the ball must have a finite centre and a positive radius, got centre " + Point(c0) +
                   ", radius " + FormatNumber(R, 10));
  margin_ = options.Margin(R);
  if (!(margin_ > 0) || !std::isfinite(margin_) || margin_ >= R)
    ThrowUsageError("sphere world planner: the clearance margin must be in (0, R), got " + FormatNumber(margin_, 10));
  const auto& disk_list = set.world.disks;
  for (size_t i = 0; i < disk_list.size(); ++i) {
    const auto& d = disk_list[i];
    const std::string name = "sphere world: disk " + std::to_string(i);
    if (!d.center.allFinite() || !(d.radius > 0) || !std::isfinite(d.radius))
      ThrowDataError(name + ": centre " + Point(d.center) + " and radius " + FormatNumber(d.radius, 10) +
                     " must be finite, the radius > 0");
    const double r = d.radius + margin_;
    if (!((d.center - c0).norm() + r <= R - margin_))
      ThrowDataError(name + " (centre " + Point(d.center) + ", radius " + FormatNumber(d.radius, 10) +
                     ") with the clearance margin " + FormatNumber(margin_, 10) +
                     " is not inside the ball B(c_0, R - margin): |c - c_0| + rho = " +
                     FormatNumber((d.center - c0).norm() + d.radius, 10) + ", R = " + FormatNumber(R, 10));
    for (size_t j = 0; j < i; ++j) {
      const double gap = (d.center - disk_list[j].center).norm();
      if (!(gap > r + disk_list[j].radius + margin_))
        ThrowDataError("sphere world: disks " + std::to_string(j) + " and " + std::to_string(i) +
                       " overlap with the clearance margin " + FormatNumber(margin_, 10) + ": |c_" + std::to_string(j) +
                       " - c_" + std::to_string(i) + "| = " + FormatNumber(gap, 10) + " <= rho_" + std::to_string(j) +
                       " + rho_" + std::to_string(i) +
                       " + 2 margin = " + FormatNumber(d.radius + disk_list[j].radius + 2 * margin_, 10));
    }
    center_.push_back(d.center);
    radius_.push_back(r);
  }
  // Bitangents of every pair: outer (cos = (r1 - r2) / d) and inner (cos = (r1 + r2) / d).
  const int k = disks();
  for (int i = 0; i < k; ++i)
    for (int j = i + 1; j < k; ++j) {
      const Eigen::Vector2d d = center_[j] - center_[i];
      const double dist = d.norm();
      const Eigen::Vector2d v = d / dist;
      for (int inner = 0; inner < 2; ++inner) {
        const double cos_a = (radius_[i] + (inner ? radius_[j] : -radius_[j])) / dist;
        const double sin_a = std::sqrt(std::max(0.0, 1 - cos_a * cos_a));
        for (double side : {1.0, -1.0}) {
          const Eigen::Vector2d n = cos_a * v + side * sin_a * Perp(v);
          const Eigen::Vector2d a = center_[i] + radius_[i] * n;
          const Eigen::Vector2d b = center_[j] + (inner ? -radius_[j] : radius_[j]) * n;
          if (!SegmentClear(a, b, i, j)) continue;
          const int na = static_cast<int>(nodes_.size());
          nodes_.push_back(a);
          node_disk_.push_back(i);
          node_angle_.push_back(AngleOf(a, center_[i]));
          nodes_.push_back(b);
          node_disk_.push_back(j);
          node_angle_.push_back(AngleOf(b, center_[j]));
          const double len = (b - a).norm();
          segment_edges_.push_back({{na + 1, len}});
          segment_edges_.push_back({{na, len}});
        }
      }
    }
}

int64_t SphereWorldGraph::static_edges() const {
  int64_t e = 0;
  for (const auto& v : segment_edges_) e += static_cast<int64_t>(v.size());
  return e / 2;
}

bool SphereWorldGraph::SegmentClear(const Eigen::Vector2d& a, const Eigen::Vector2d& b, int skip1, int skip2) const {
  const Eigen::Vector2d ab = b - a;
  const double ab2 = ab.squaredNorm();
  for (int k = 0; k < disks(); ++k) {
    if (k == skip1 || k == skip2) continue;
    const Eigen::Vector2d ac = center_[k] - a;
    const double u = ab2 > 0 ? std::clamp(ac.dot(ab) / ab2, 0.0, 1.0) : 0.0;
    if ((ac - u * ab).squaredNorm() < radius_[k] * radius_[k]) return false;
  }
  return true;
}

std::string SphereWorldGraph::Inadmissible(const Eigen::Vector2d& z) const {
  if (!z.allFinite()) return "not finite";
  const double r0 = (z - set_.ball_center).norm();
  if (!(r0 < set_.ball_radius))
    return "outside the ball (|z - c_0| = " + FormatNumber(r0, 10) + " >= R = " + FormatNumber(set_.ball_radius, 10) +
           ")";
  for (int k = 0; k < disks(); ++k) {
    const double r = (z - center_[k]).norm();
    if (r < radius_[k]) {
      const std::string i = std::to_string(k);
      return "inside disk " + i + " with its clearance margin (|z - c_" + i + "| = " + FormatNumber(r, 10) + " < rho_" +
             i + " + margin = " + FormatNumber(radius_[k], 10) + ")";
    }
  }
  return {};
}

SphereWorldGraph::GoalTree SphereWorldGraph::TreeTo(const Eigen::Vector2d& goal) const {
  const std::string why = Inadmissible(goal);
  if (!why.empty()) ThrowDataError("sphere world planner: goal z = " + Point(goal) + ": " + why);
  GoalTree t;
  t.graph_ = this;
  t.goal_ = goal;
  const int S = static_cast<int>(nodes_.size()), k = disks();
  t.point_ = nodes_;
  t.disk_ = node_disk_;
  t.angle_ = node_angle_;
  std::vector<double> goal_edge(static_cast<size_t>(S), kInf);
  for (int i = 0; i < k; ++i)
    for (const Eigen::Vector2d& p : PointTangents(goal, center_[i], radius_[i])) {
      t.point_.push_back(p);
      t.disk_.push_back(i);
      t.angle_.push_back(AngleOf(p, center_[i]));
      goal_edge.push_back(SegmentClear(goal, p, i, -1) ? (goal - p).norm() : kInf);
    }
  const int M = static_cast<int>(t.point_.size());
  t.circle_nodes_.assign(static_cast<size_t>(k), {});
  for (int n = 0; n < M; ++n) t.circle_nodes_[static_cast<size_t>(t.disk_[n])].push_back(n);
  std::vector<int> position(static_cast<size_t>(M));
  for (auto& list : t.circle_nodes_) {
    std::sort(list.begin(), list.end(), [&](int a, int b) { return t.angle_[a] < t.angle_[b]; });
    for (size_t q = 0; q < list.size(); ++q) position[static_cast<size_t>(list[q])] = static_cast<int>(q);
  }
  // Dijkstra from the goal; next_ points towards it, next_sign_ is the arc's
  // orientation going that way (0: a segment).
  t.dist_.assign(static_cast<size_t>(M), kInf);
  t.next_.assign(static_cast<size_t>(M), -1);
  t.next_sign_.assign(static_cast<size_t>(M), 0);
  using Item = std::pair<double, int>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> queue;
  for (int n = S; n < M; ++n)
    if (goal_edge[static_cast<size_t>(n)] < kInf) {
      t.dist_[n] = goal_edge[static_cast<size_t>(n)];
      queue.push({t.dist_[n], n});
    }
  auto relax = [&](int u, int v, double len, int sign_v_to_u) {
    const double d = t.dist_[u] + len;
    if (d < t.dist_[v]) {
      t.dist_[v] = d;
      t.next_[v] = u;
      t.next_sign_[v] = sign_v_to_u;
      queue.push({d, v});
    }
  };
  while (!queue.empty()) {
    const auto [d, u] = queue.top();
    queue.pop();
    if (d > t.dist_[u]) continue;
    if (u < S)
      for (const Edge& e : segment_edges_[static_cast<size_t>(u)]) relax(u, e.to, e.length, 0);
    const auto& list = t.circle_nodes_[static_cast<size_t>(t.disk_[u])];
    const int q = static_cast<int>(list.size());
    if (q < 2) continue;
    const double r = radius_[static_cast<size_t>(t.disk_[u])];
    const int pu = position[static_cast<size_t>(u)];
    const int ccw = list[static_cast<size_t>((pu + 1) % q)], cw = list[static_cast<size_t>((pu + q - 1) % q)];
    // v = ccw neighbour: from v to u is clockwise; v = cw neighbour: from v to u is counter-clockwise.
    relax(u, ccw, r * CcwGap(t.angle_[u], t.angle_[ccw]), -1);
    relax(u, cw, r * CcwGap(t.angle_[cw], t.angle_[u]), +1);
  }
  return t;
}

SphereWorldGraph::GoalTree::Best SphereWorldGraph::GoalTree::Search(const Eigen::Vector2d& start) const {
  const SphereWorldGraph& g = *graph_;
  const std::string why = g.Inadmissible(start);
  if (!why.empty()) ThrowDataError("sphere world planner: start z = " + Point(start) + ": " + why);
  Best best{kInf, -1, Eigen::Vector2d::Zero(), -1, 0};
  if (g.SegmentClear(start, goal_, -1, -1)) best = {(goal_ - start).norm(), -1, goal_, -1, 0};
  for (int i = 0; i < g.disks(); ++i) {
    const auto& list = circle_nodes_[static_cast<size_t>(i)];
    if (list.empty()) continue;
    const double r = g.radius_[static_cast<size_t>(i)];
    for (const Eigen::Vector2d& p : PointTangents(start, g.center_[static_cast<size_t>(i)], r)) {
      const double to_p = (p - start).norm();
      if (to_p >= best.length || !g.SegmentClear(start, p, i, -1)) continue;
      const double a = AngleOf(p, g.center_[static_cast<size_t>(i)]);
      // The first node counter-clockwise of p (at or after a) and the first clockwise.
      const auto it = std::lower_bound(list.begin(), list.end(), a, [&](int n, double x) { return angle_[n] < x; });
      const int ccw = it == list.end() ? list.front() : *it;
      const int cw = it == list.begin() ? list.back() : *(it - 1);
      const double via_ccw = to_p + r * CcwGap(a, angle_[ccw]) + dist_[ccw];
      const double via_cw = to_p + r * CcwGap(angle_[cw], a) + dist_[cw];
      if (via_ccw < best.length) best = {via_ccw, ccw, p, i, +1};
      if (via_cw < best.length) best = {via_cw, cw, p, i, -1};
    }
  }
  return best;
}

double SphereWorldGraph::GoalTree::DistanceFrom(const Eigen::Vector2d& start) const {
  if (start == goal_) return 0;
  return Search(start).length;
}

ZPath SphereWorldGraph::GoalTree::PathFrom(const Eigen::Vector2d& start) const {
  ZPath path;
  path.start = start;
  path.goal = goal_;
  if (start == goal_) {
    const std::string why = graph_->Inadmissible(start);
    if (!why.empty()) ThrowDataError("sphere world planner: start z = " + Point(start) + ": " + why);
    return path;
  }
  const Best best = Search(start);
  // Z is connected and the ends are admissible, so a path exists; none means a bug.
  if (!(best.length < kInf))
    ThrowInternal("sphere world planner: no path from " + Point(start) + " to " + Point(goal_));
  const SphereWorldGraph& g = *graph_;
  auto segment = [&](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    ZPathPiece p;
    p.from = a;
    p.to = b;
    p.length = (b - a).norm();
    if (p.length > 0) path.pieces.push_back(p);
  };
  auto arc = [&](int disk, const Eigen::Vector2d& a, double angle_a, const Eigen::Vector2d& b, double angle_b,
                 int sign) {
    const double r = g.radius_[static_cast<size_t>(disk)];
    const double gap = sign > 0 ? CcwGap(angle_a, angle_b) : CcwGap(angle_b, angle_a);
    if (gap == 0) return;
    if (!path.pieces.empty() && path.pieces.back().arc && path.pieces.back().disk == disk &&
        (path.pieces.back().sweep > 0) == (sign > 0)) {
      ZPathPiece& last = path.pieces.back();  // one arc through a node: merge
      last.sweep += sign * gap;
      last.length = r * std::abs(last.sweep);
      last.to = b;
      return;
    }
    ZPathPiece p;
    p.arc = true;
    p.disk = disk;
    p.center = g.center_[static_cast<size_t>(disk)];
    p.radius = r;
    p.angle0 = angle_a;
    p.sweep = sign * gap;
    p.length = r * gap;
    p.from = a;
    p.to = b;
    path.pieces.push_back(p);
  };
  if (best.node < 0) {
    segment(start, goal_);
  } else {
    segment(start, best.tangent_point);
    arc(best.disk, best.tangent_point, AngleOf(best.tangent_point, g.center_[static_cast<size_t>(best.disk)]),
        point_[best.node], angle_[best.node], best.sign);
    for (int u = best.node;;) {
      const int v = next_[u];
      if (v < 0) {
        segment(point_[u], goal_);
        break;
      }
      if (next_sign_[u] == 0)
        segment(point_[u], point_[v]);
      else
        arc(disk_[u], point_[u], angle_[u], point_[v], angle_[v], next_sign_[u]);
      u = v;
    }
  }
  path.length = 0;
  for (const ZPathPiece& p : path.pieces) path.length += p.length;
  return path;
}

ZPath SphereWorldGraph::ShortestPath(const Eigen::Vector2d& start, const Eigen::Vector2d& goal) const {
  return TreeTo(goal).PathFrom(start);
}

// ---------------------------------------------------------------- pull-back
namespace {

// The block's z-paths: pair b follows *paths[b] with the time law of the flow.
class SphereZPaths final : public planner::BlockZPaths {
 public:
  SphereZPaths(const PlanOptions& o, std::vector<const ZPath*> paths)
      : o_(o),
        law_(TimeLawOf(o.flow)),
        paths_(std::move(paths)),
        hint_(paths_.size(), 0),
        zdot_(2, static_cast<Eigen::Index>(o.samples) * static_cast<Eigen::Index>(paths_.size())) {}

  void Samples(int k, double t, Eigen::Ref<Eigen::Matrix2Xd> z) override {
    const Eigen::Index B = static_cast<Eigen::Index>(paths_.size());
    for (Eigen::Index b = 0; b < B; ++b) {
      const ZPath& p = *paths_[static_cast<size_t>(b)];
      Eigen::Vector2d tangent;
      z.col(b) = p.At(PathArcLength(law_, p.length, o_.lambda, t), &hint_[static_cast<size_t>(b)], &tangent);
      zdot_.col(static_cast<Eigen::Index>(k) * B + b) = PathSpeed(law_, p.length, o_.lambda, t) * tangent;
    }
  }
  Eigen::Vector2d At(Eigen::Index b, double t) const override {
    const ZPath& p = *paths_[static_cast<size_t>(b)];
    return p.At(PathArcLength(law_, p.length, o_.lambda, t));
  }
  // The path's own velocity at the sample (sdot times the unit tangent).
  Eigen::Vector2d SampleVelocity(Eigen::Index b, int k, double, const Eigen::Vector2d&) const override {
    return zdot_.col(static_cast<Eigen::Index>(k) * static_cast<Eigen::Index>(paths_.size()) + b);
  }
  double Length(Eigen::Index b) const override { return paths_[static_cast<size_t>(b)]->length; }

  // Path length and largest speed between the samples: a piece [t_a, t_b] is
  // bisected in time (batched warm inverses from x(t_a)) until its world
  // chord is at most path_chord_relative times the samples' polyline, except
  // that on a piecewise-affine g a piece whose z-path is one straight segment
  // with equal Jacobians at both ends lies in one linear region and is exactly
  // straight. At most path_refinement_rounds rounds; the polyline's length
  // and speeds are lower bounds of the curve's (exact for resolved pieces).
  void Refine(const DiffeoMap& g, const Normalization& n, const PlanOptions& o, const Eigen::VectorXd& times,
              const Eigen::Matrix2Xd& X, const Eigen::MatrixXd& J, Trajectory* out,
              planner::BlockInverse& invert) override {
    struct Piece {
      Eigen::Index b;
      int step;  // the samples' interval [t_step, t_step+1] the piece lies in
      double ta, tb;
      Eigen::Vector2d xa, xb;
      Eigen::Matrix2d Ja, Jb;
    };
    const Eigen::Index B = static_cast<Eigen::Index>(paths_.size());
    const int N = static_cast<int>(times.size());
    const Eigen::Vector2d inv_scale = n.scale.cwiseInverse();
    const bool affine = g.is_piecewise_affine();
    if (o.keep_refined_path)
      for (Eigen::Index b = 0; b < B; ++b) out[b].path_world = out[b].x_world;
    auto world = [&](const Eigen::Vector2d& v) { return v.cwiseProduct(inv_scale).norm(); };
    auto piece_of = [&](Eigen::Index b, double t) {
      const ZPath& p = *paths_[static_cast<size_t>(b)];
      size_t hint = 0;
      p.At(PathArcLength(law_, p.length, o.lambda, t), &hint);
      return hint;
    };
    auto straight = [&](const Piece& c) {
      if (!affine) return false;
      const double scale = std::max(c.Ja.cwiseAbs().maxCoeff(), c.Jb.cwiseAbs().maxCoeff());
      if ((c.Ja - c.Jb).cwiseAbs().maxCoeff() > 1e-12 * scale) return false;
      const ZPath& p = *paths_[static_cast<size_t>(c.b)];
      if (p.pieces.empty()) return true;
      const size_t ia = piece_of(c.b, c.ta), ib = piece_of(c.b, c.tb);
      return ia == ib && !p.pieces[ia].arc;
    };
    std::vector<double> limit(static_cast<size_t>(B)), length(static_cast<size_t>(B), 0.0);
    std::vector<int64_t> points(static_cast<size_t>(B), 1);
    std::vector<Piece> open;
    for (Eigen::Index b = 0; b < B; ++b) {
      out[b].step_length = Eigen::VectorXd::Zero(N);
      limit[static_cast<size_t>(b)] = o.path_chord_relative * out[b].path_length;
      for (int k = 0; k + 1 < N; ++k) {
        const Eigen::Index ca = static_cast<Eigen::Index>(k) * B + b, cb = ca + B;
        open.push_back({b, k, times(k), times(k + 1), X.col(ca), X.col(cb),
                        Eigen::Map<const Eigen::Matrix2d>(J.col(ca).data()),
                        Eigen::Map<const Eigen::Matrix2d>(J.col(cb).data())});
      }
    }
    Eigen::Matrix2Xd zm, zdotm, guess, xm;
    for (int round = 0; !open.empty(); ++round) {
      std::vector<Piece> split;
      for (const Piece& c : open) {
        const double chord = world(c.xb - c.xa);
        if (round >= o.path_refinement_rounds || chord == 0 || straight(c) ||
            chord <= limit[static_cast<size_t>(c.b)]) {
          length[static_cast<size_t>(c.b)] += chord;
          points[static_cast<size_t>(c.b)] += 1;
          out[c.b].step_length(c.step + 1) += chord;
        } else {
          split.push_back(c);
        }
      }
      if (split.empty()) break;
      const Eigen::Index A = static_cast<Eigen::Index>(split.size());
      zm.resize(2, A);
      zdotm.resize(2, A);
      guess.resize(2, A);
      for (Eigen::Index a = 0; a < A; ++a) {
        const Piece& c = split[static_cast<size_t>(a)];
        const ZPath& p = *paths_[static_cast<size_t>(c.b)];
        const double tm = 0.5 * (c.ta + c.tb);
        Eigen::Vector2d tangent;
        zm.col(a) = p.At(PathArcLength(law_, p.length, o.lambda, tm), nullptr, &tangent);
        zdotm.col(a) = PathSpeed(law_, p.length, o.lambda, tm) * tangent;
        guess.col(a) = c.xa;
      }
      invert(zm, guess, &xm);
      PointBatch ym;
      Eigen::MatrixXd Jm;
      g.EvaluateWithJacobian(xm, &ym, &Jm);
      std::vector<Piece> next;
      next.reserve(2 * split.size());
      for (Eigen::Index a = 0; a < A; ++a) {
        const Piece& c = split[static_cast<size_t>(a)];
        const Eigen::Matrix2d Gm = Eigen::Map<const Eigen::Matrix2d>(Jm.col(a).data());
        Trajectory& tr = out[c.b];
        tr.max_speed = std::max(tr.max_speed, world(Gm.partialPivLu().solve(Eigen::Vector2d(zdotm.col(a)))));
        tr.max_inverse_residual =
            std::max(tr.max_inverse_residual, (ym.col(a) - zm.col(a)).norm() / std::max(1.0, zm.col(a).norm()));
        const double tm = 0.5 * (c.ta + c.tb);
        next.push_back({c.b, c.step, c.ta, tm, c.xa, xm.col(a), c.Ja, Gm});
        next.push_back({c.b, c.step, tm, c.tb, xm.col(a), c.xb, Gm, c.Jb});
      }
      open.swap(next);
    }
    for (Eigen::Index b = 0; b < B; ++b) {
      out[b].path_length = length[static_cast<size_t>(b)];
      out[b].path_points = points[static_cast<size_t>(b)];
    }
  }

 private:
  const PlanOptions& o_;
  const PathTimeLaw law_;
  const std::vector<const ZPath*> paths_;
  std::vector<size_t> hint_;  // per pair: the piece the last sample fell in
  Eigen::Matrix2Xd zdot_;     // column k * B + b: zdot of pair b at sample k
};

}  // namespace

std::vector<Trajectory> PlanSphereWorldPairList(const DiffeoMap& g, const Normalization& n,
                                                const SphereWorldGraph& graph, const Eigen::Matrix2Xd& starts_world,
                                                const Eigen::Matrix2Xd& goals_world,
                                                const std::vector<Eigen::Index>& pairs, const PlanOptions& o,
                                                PlanStats* stats_out, std::vector<ZPath>* paths_out) {
  ThrowUnlessValid(o);
  DC_THROW_UNLESS(g.dim() == 2 && n.scale.size() == 2);
  const auto clock = std::chrono::steady_clock::now();
  const Eigen::Index G = goals_world.cols();
  const auto blocks = planner::WholeBlocks(pairs, starts_world.cols() * G, "PlanSphereWorldPairList");
  const Eigen::Matrix2Xd xs = n.ToModel(Eigen::MatrixXd(starts_world)), xg = n.ToModel(Eigen::MatrixXd(goals_world));
  PointBatch zs, zg;
  g.Evaluate(xs, &zs);
  g.Evaluate(xg, &zg);
  auto check = [&](const char* what, const Eigen::Matrix2Xd& world, const PointBatch& z) {
    for (Eigen::Index i = 0; i < z.cols(); ++i) {
      const std::string why = graph.Inadmissible(z.col(i));
      if (!why.empty())
        ThrowDataError(std::string(what) + " " + std::to_string(i) + " " + Point(world.col(i)) +
                       ": z = " + Point(z.col(i)) + " is not in the sphere world Z: " + why);
    }
  };
  check("start", starts_world, zs);
  check("goal", goals_world, zg);
  // A graph search per goal the pairs use, then each start's path read from its tree.
  std::vector<char> used(static_cast<size_t>(G), 0);
  for (Eigen::Index p : pairs) used[static_cast<size_t>(p % G)] = 1;
  std::vector<SphereWorldGraph::GoalTree> trees(static_cast<size_t>(G));
  tbb::parallel_for(Eigen::Index{0}, G, [&](Eigen::Index j) {
    if (used[static_cast<size_t>(j)]) trees[static_cast<size_t>(j)] = graph.TreeTo(zg.col(j));
  });
  std::vector<ZPath> paths(pairs.size());
  tbb::parallel_for(size_t{0}, pairs.size(), [&](size_t q) {
    paths[q] = trees[static_cast<size_t>(pairs[q] % G)].PathFrom(zs.col(pairs[q] / G));
  });
  auto paths_of = [&](size_t first, size_t end) -> std::unique_ptr<planner::BlockZPaths> {
    std::vector<const ZPath*> block;
    for (size_t q = first; q < end; ++q) block.push_back(&paths[q]);
    return std::make_unique<SphereZPaths>(o, std::move(block));
  };
  std::vector<Trajectory> out = planner::PlanBlocks(g, n, o, xs, xg, pairs, blocks, paths_of, clock, stats_out);
  if (paths_out) *paths_out = std::move(paths);
  return out;
}

std::vector<Trajectory> PlanSphereWorldPairs(const DiffeoMap& g, const Normalization& n, const SphereWorldGraph& graph,
                                             const Eigen::Matrix2Xd& starts_world, const Eigen::Matrix2Xd& goals_world,
                                             const PlanOptions& o, PlanStats* stats_out,
                                             std::vector<ZPath>* paths_out) {
  std::vector<Eigen::Index> all(static_cast<size_t>(starts_world.cols() * goals_world.cols()));
  for (size_t p = 0; p < all.size(); ++p) all[p] = static_cast<Eigen::Index>(p);
  return PlanSphereWorldPairList(g, n, graph, starts_world, goals_world, all, o, stats_out, paths_out);
}

}  // namespace diffeocert
