// Planning in a sphere world Z = B(c_0, R) \ (D_1 u ... u D_k) (issue 26,
// docs/sphere-worlds.md, docs/sphere-world-planning.md): shortest z-paths
// among the disks, pulled back through g^{-1}.
//
// Shortest paths. Every disk is inflated by a clearance margin m (z units):
// the planner works among the closed disks B[c_i, rho_i + m], so every point
// of every path is at distance >= rho_i + m from c_i (up to the rounding of a
// cos/sin, ~1e-15 relative). The shortest path among disjoint convex obstacles
// in the plane is a chain of segments tangent to the obstacles (bitangents,
// point-disk tangents, the point-point segment) and arcs of their boundaries
// between tangent points; the visibility graph holds all of them and Dijkstra
// finds the shortest. All-pairs: the disk-disk bitangents and their arc nodes
// are built once (SphereWorldGraph); a goal adds its tangents and one Dijkstra
// (GoalTree); a start only adds its own tangents and reads the tree.
//
// Why the path stays in the ball: the inflated disks lie in B(c_0, R - m)
// (checked when the graph is built) and the ends lie in the open ball; every
// segment joins two such points and the ball is convex, every arc lies on an
// inflated disk's circle, so the whole path lies in the open ball (and the
// ball's boundary never constrains a shortest path: it lies in the convex hull
// of its ends and the disks). Z is connected, so every pair of admissible ends
// is joined; ends inside an inflated disk or outside the ball are refused.
//
// Time law (PathTimeLaw): the arc length s(t) travelled along the path of
// length L.
//   kConstantSpeed: s = min(lambda t, L), z-speed lambda, arrival at L / lambda
//                   (the paper's finite-time flow S8 along the path);
//   kExponential:   s = L (1 - e^{-lambda t}), z-speed lambda (L - s) (the
//                   natural gradient flow's decay of the distance to go, Thm 1,
//                   measured along the path); arrival by tolerance only.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include <diffeocert/planner/trajectories.h>
#include <diffeocert/src/map.h>
#include <diffeocert/src/normalization.h>
#include <diffeocert/src/sphere_world.h>

namespace diffeocert {

// The free set: the ball B(c_0, R) and its disks.
struct SphereWorldSet {
  Eigen::Vector2d ball_center = Eigen::Vector2d::Zero();  // c_0
  double ball_radius = 0;                                 // R
  SphereWorld world;
};

struct SphereWorldPathOptions {
  // The clearance margin m in z units; 0 or negative: relative_margin * R.
  double margin = 0;
  double relative_margin = 1e-6;
  double Margin(double ball_radius) const { return margin > 0 ? margin : relative_margin * ball_radius; }
};

// One piece of a z-path: a segment from `from` to `to`, or an arc of the
// circle (center, radius) from angle `angle0` through the signed `sweep`
// (counter-clockwise positive); `from`/`to` are the arc's ends too.
struct ZPathPiece {
  bool arc = false;
  Eigen::Vector2d from = Eigen::Vector2d::Zero(), to = Eigen::Vector2d::Zero();
  Eigen::Vector2d center = Eigen::Vector2d::Zero();
  double radius = 0, angle0 = 0, sweep = 0;
  double length = 0;
  int disk = -1;  // the arc's disk
};

struct ZPath {
  std::vector<ZPathPiece> pieces;  // empty for start == goal
  Eigen::Vector2d start = Eigen::Vector2d::Zero(), goal = Eigen::Vector2d::Zero();
  double length = 0;

  // The point and unit tangent at arc length s (clamped to [0, length]).
  // `hint`: the piece to start looking from (monotone sampling is O(1)); updated.
  Eigen::Vector2d At(double s, size_t* hint = nullptr, Eigen::Vector2d* tangent = nullptr) const;
  // Points at the given arc lengths (increasing for the fast path).
  Eigen::Matrix2Xd Sample(const Eigen::VectorXd& arc_lengths) const;
};

enum class PathTimeLaw { kConstantSpeed, kExponential };
const char* PathTimeLawName(PathTimeLaw law);  // "constant-speed", "exponential"
// The finite-time flow follows the path at constant speed, the natural gradient exponentially.
PathTimeLaw TimeLawOf(Flow flow);
// s(t) and sdot(t) along a path of length `length`.
double PathArcLength(PathTimeLaw law, double length, double lambda, double t);
double PathSpeed(PathTimeLaw law, double length, double lambda, double t);

// The static part of the visibility graph: the inflated disks, their
// bitangents and the tangent points on each circle.
class SphereWorldGraph {
 public:
  // Throws Error(kDataError) "sphere world: ..." when the disks (inflated by
  // the margin) overlap or leave B(c_0, R - m), or a number is not finite.
  SphereWorldGraph(const SphereWorldSet& set, const SphereWorldPathOptions& options = {});

  const SphereWorldSet& set() const { return set_; }
  double margin() const { return margin_; }
  int disks() const { return static_cast<int>(radius_.size()); }
  double inflated_radius(int i) const { return radius_[static_cast<size_t>(i)]; }
  int64_t static_nodes() const { return static_cast<int64_t>(nodes_.size()); }
  int64_t static_edges() const;

  // Empty if z is an admissible end (in the open ball, outside every inflated
  // disk); otherwise why not, e.g. "inside disk 1 (|z - c_1| = 0.2 < rho_1 + m = 0.3000003)".
  std::string Inadmissible(const Eigen::Vector2d& z) const;

  // Shortest paths to one goal from every admissible start (Dijkstra from the goal).
  class GoalTree {
   public:
    const Eigen::Vector2d& goal() const { return goal_; }
    // The shortest path from `start` (Error(kDataError) if inadmissible).
    ZPath PathFrom(const Eigen::Vector2d& start) const;
    // Its length only.
    double DistanceFrom(const Eigen::Vector2d& start) const;

   private:
    friend class SphereWorldGraph;
    struct Best {
      double length;
      int node;                       // first node reached from the start (-1: straight to the goal)
      Eigen::Vector2d tangent_point;  // on `disk`, where the start's tangent touches
      int disk;
      int sign;  // the arc from the tangent point to `node`: +1 counter-clockwise, -1 clockwise
    };
    Best Search(const Eigen::Vector2d& start) const;
    const SphereWorldGraph* graph_ = nullptr;
    Eigen::Vector2d goal_;
    // Nodes: the graph's static nodes, then the goal's tangent points.
    std::vector<Eigen::Vector2d> point_;
    std::vector<int> disk_;  // the circle a node lies on
    std::vector<double> angle_;
    std::vector<double> dist_;    // to the goal
    std::vector<int> next_;       // next node towards the goal; -1: the goal itself
    std::vector<int> next_sign_;  // 0: a segment to next_; +-1: an arc (orientation)
    // Per circle, its nodes sorted by angle.
    std::vector<std::vector<int>> circle_nodes_;
  };
  GoalTree TreeTo(const Eigen::Vector2d& goal) const;
  // One pair (builds the goal's tree).
  ZPath ShortestPath(const Eigen::Vector2d& start, const Eigen::Vector2d& goal) const;

  // The closed segment [a, b] keeps distance >= inflated radius from every
  // disk but `skip1`, `skip2` (exactly, up to rounding).
  bool SegmentClear(const Eigen::Vector2d& a, const Eigen::Vector2d& b, int skip1, int skip2) const;

 private:
  struct Edge {
    int to;
    double length;
  };
  void AddArcEdges(const std::vector<std::vector<int>>& circle_nodes, const std::vector<double>& angle,
                   const std::vector<Eigen::Vector2d>& point, std::vector<std::vector<Edge>>* adj) const;

  SphereWorldSet set_;
  double margin_ = 0;
  std::vector<Eigen::Vector2d> center_;
  std::vector<double> radius_;  // inflated
  // Static nodes (bitangent ends) and their segment edges.
  std::vector<Eigen::Vector2d> nodes_;
  std::vector<int> node_disk_;
  std::vector<double> node_angle_;
  std::vector<std::vector<Edge>> segment_edges_;
};

// Every (start, goal) pair, start-major as PlanPairs (pair p = i * goals + j):
// the shortest z-path between g(start) and g(goal) in the sphere world,
// followed with the time law of options.flow (TimeLawOf) and pulled back
// through g^{-1}, each sample's inverse warm-started from the previous one
// (DiffeoMap::InverseFrom), blocks of pairs in parallel (TBB), the block's
// samples stepped together. The Trajectory fields are PlanPairs's, with:
//   z                 the samples of the z-path (in Z);
//   velocity_world    G^{-1} zdot, zdot = sdot(t) times the path's unit tangent;
//   z_distance        the z-path's length L (not |z0 - z*|);
//   finite_time_arrival  L / lambda (constant speed);
//   path_length, max_speed  over the samples refined in time until every
//                     chord is at most path_chord_relative of the length (on a
//                     relu map a straight z-piece with equal Jacobians at its
//                     ends is exact); a polyline, so lower bounds of the curve's;
//   path_points       the refined polyline's points.
// `paths` (optional) receives every pair's z-path. Starts or goals whose image
// is not in Z (inside an inflated disk, outside the ball) are refused with
// Error(kDataError) "start i (x, y): z = (..): inside disk k (...)".
std::vector<Trajectory> PlanSphereWorldPairs(const DiffeoMap& g, const Normalization& normalization,
                                             const SphereWorldGraph& graph, const Eigen::Matrix2Xd& starts_world,
                                             const Eigen::Matrix2Xd& goals_world, const PlanOptions& options = {},
                                             PlanStats* stats = nullptr, std::vector<ZPath>* paths = nullptr);

// The pairs `pairs` only (indices i * goals + j), in that order: a share of an
// all-pairs plan (plan --shard). Whole blocks of PairBlockSize(starts x goals),
// increasing, as PlanPairList; each pair's trajectory then equals the one
// PlanSphereWorldPairs gives, bit for bit.
std::vector<Trajectory> PlanSphereWorldPairList(const DiffeoMap& g, const Normalization& normalization,
                                                const SphereWorldGraph& graph, const Eigen::Matrix2Xd& starts_world,
                                                const Eigen::Matrix2Xd& goals_world,
                                                const std::vector<Eigen::Index>& pairs, const PlanOptions& options = {},
                                                PlanStats* stats = nullptr, std::vector<ZPath>* paths = nullptr);

}  // namespace diffeocert
