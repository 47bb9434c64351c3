// Training data for a learned planner: safe samples labelled with their
// cost-to-go to a goal inside a SafeSet, and unsafe samples (outside the set
// and on its boundary), all in world coordinates.
//
// Two label sources:
//  - kRrt: the paper's construction. A tree is grown from the goal (RRT with a
//    fixed step); every node is a safe sample and its label is the length of
//    its tree path to the goal. Tree edges are collision-checked against the
//    polygon edges, so every label is the length of a feasible path and hence
//    >= the exact geodesic distance.
//  - kGeodesic: the exact shortest-path length inside the (closed) set
//    (geometry::GeodesicDistance: visibility graph over the polygon vertices
//    plus the goal, Dijkstra). Samples are uniform inside.
// Unsafe samples carry cost +inf; the trainer maps them to c_bar + delta.
// LabelledData::raw_label of generated data says where a sample came from:
// 0 safe, 1 on the boundary, 2 uniform outside, 3 within the band outside.
// Everything is deterministic for a given seed (std::mt19937_64 drawn through
// src/portable_random.h: the same numbers with every standard library).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include <diffeocert/geometry/geodesic.h>
#include <diffeocert/geometry/safe_set.h>
#include <diffeocert/src/labelled_data.h>

namespace diffeocert::train {

using geometry::Box;
using geometry::Point2;
using geometry::SafeSet;
// Shortest paths inside the set live in geometry/geodesic.h (shared with the planner).
using geometry::GeodesicDistance;
using geometry::SetGeometry;

enum class LabelSource { kRrt, kGeodesic };
const char* LabelSourceName(LabelSource s);  // "rrt" / "geodesic"
// Throws Error(kUsage) for anything but "rrt" / "geodesic".
LabelSource ParseLabelSource(const std::string& name);

struct DataGenerationOptions {
  LabelSource labels = LabelSource::kGeodesic;
  int safe_samples = 5000;      // RRT nodes (goal included) or uniform inside samples
  int boundary_samples = 5000;  // unsafe, evenly spread by arc length over all rings
  int outside_samples = 0;      // unsafe, uniform in the box outside the set
  // Unsafe samples just outside the boundary (distance <= near_boundary_band):
  // they make the level set hug the walls where the certificate is decided.
  int near_boundary_samples = 0;
  double near_boundary_band = 0.25;
  // Sampling box (world); default: the set's bounding box.
  std::optional<Box> box;
  // RRT: extension step (metres) and iteration cap (0: 1000 * safe_samples).
  double rrt_step = 0.25;
  int64_t rrt_max_iterations = 0;
  uint64_t seed = 1;
};

// Requires goal strictly inside the set (else Error(kDataError)).
LabelledData GenerateLabelledData(const SafeSet& set, const Point2& goal, const DataGenerationOptions& options);

// Appends `count` unsafe samples uniform outside the set within `box` and
// `near_count` within `band` outside the boundary (cost +inf).
LabelledData SampleUnsafe(const SafeSet& set, int outside_count, int near_count, double band, const Box& box,
                          std::mt19937_64& rng);

struct RrtOptions {
  int nodes = 5000;
  double step = 0.25;
  int64_t max_iterations = 0;  // 0: 1000 * nodes
  std::optional<Box> box;      // sampling box; default bounding box
};

struct RrtTree {
  std::vector<Point2> nodes;  // nodes[0] = root (the goal)
  std::vector<int> parent;    // parent[0] = -1
  std::vector<double> cost;   // tree path length to the root
};

// RRT rooted at `root`: uniform samples in the box, nearest node, one step
// towards the sample, kept if the new node is inside and the segment is free.
RrtTree GrowRrt(const SafeSet& set, const Point2& root, const RrtOptions& options, std::mt19937_64& rng);

}  // namespace diffeocert::train
