// A sphere world in z-space (the paper's Remark after Corollary 1; Rimon and
// Koditschek 1992): Z = B(c_0, R) \ (D_1 u ... u D_k), open disks
// D_i = B(c_i, rho_i) whose closures are pairwise disjoint and inside the
// open ball. Each hole of the safe set is assigned one disk (its ring must
// map *inside* the disk) or none (its ring must map outside the ball, the
// single-ball case). The outer ring always maps outside the ball. With no
// disks this is today's certificate. What is proved: docs/sphere-worlds.md.
//
// This header only describes the set and how it is written down (model
// metadata key "sphere_world", certificates, property files); the proofs are
// in verify/, the planners in planner/.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

namespace diffeocert {

struct SphereWorldDisk {
  Eigen::Vector2d center = Eigen::Vector2d::Zero();  // c_i, z-space (model output coordinates)
  double radius = 0;                                 // rho_i > 0
  // A world point strictly inside the hole this disk is assigned to: how a
  // disk finds its hole in a safe set (robust to the order in which a map
  // file lists its holes). Matched by point-in-hole, never by index.
  Eigen::Vector2d hole_world = Eigen::Vector2d::Zero();
};

struct SphereWorld {
  std::vector<SphereWorldDisk> disks;
  bool empty() const { return disks.empty(); }
};

// JSON: {"disks": [{"center": [x, y], "radius": r, "hole_world": [x, y]}, ...]}
// (all numbers finite, radii > 0). Throws Error(kDataError)
// "<source>: sphere_world.disks[i].<field>: <what>".
SphereWorld ParseSphereWorldJson(const std::string& text, const std::string& source);
// Shortest round-trip decimal for every number (std::to_chars), so a model's
// disks are read back bit for bit.
std::string SphereWorldToJson(const SphereWorld& world);

}  // namespace diffeocert
