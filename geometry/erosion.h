// A disk robot of radius rho is safe where its centre keeps distance >= rho
// from every obstacle: the safe set eroded by the disk. The exact erosion has
// circular arcs at reflex corners; this computes a polygon inside it:
//   eroded = S \ ((frame \ S) (+) P),
// P a regular polygon that contains the disk of radius rho + margin (checked
// in exact arithmetic), (+) CGAL's exact Minkowski sum, \ CGAL's exact Boolean
// difference (Epeck). Since P contains the disk, every point of the result is
// at distance >= rho + margin from the complement of S. The vertices are then
// rounded to doubles, which moves each point of the boundary by at most
// `margin` (the margin is 8 ulps of the largest coordinate), so the doubles'
// polygon keeps distance >= rho. (CGAL's straight-skeleton inset is not used:
// its mitred corners leave the erosion at reflex corners.)
#pragma once

#include <diffeocert/geometry/safe_set.h>

namespace diffeocert::geometry {

struct Erosion {
  SafeSet set;        // the eroded safe set (doubles)
  double radius = 0;  // rho
  double margin = 0;  // the extra erosion that covers the rounding to doubles
  int sides = 0;      // of the polygon P around the disk
};

// Throws Error(kUsage) for rho < 0 or non-finite, Error(kDataError) when
// nothing of the set survives ("<source>: nothing is left after eroding by rho").
Erosion ErodeSafeSet(const SafeSet& set, double rho, int sides = 32);

}  // namespace diffeocert::geometry
