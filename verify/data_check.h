// Statement S10: the labelled data against the certified set X' = {x : |g(x) - c| < r}.
// The share of safe samples inside X' is measured (double evaluation); an
// unsafe sample inside X' is a violation only when proved with rounding bounds.
#pragma once

#include <vector>

#include <diffeocert/src/labelled_data.h>
#include <diffeocert/src/map.h>
#include <diffeocert/src/normalization.h>
#include <diffeocert/src/sphere_world.h>
#include <diffeocert/verify/map_enclosure.h>

namespace diffeocert::verify {

struct DataCheckResult {
  int safe_total = 0;
  int safe_inside = 0;
  double safe_share = 0;  // safe_inside / safe_total
  int unsafe_total = 0;
  int unsafe_inside = 0;  // by double evaluation
  int unsafe_inside_proved = 0;
  std::vector<int> unsafe_inside_indices;  // the first few, proved inside
  bool has_violation() const { return unsafe_inside_proved > 0; }
};

// `disks` (a sphere world, verify/sphere_world_certificate.h): X' = g^{-1}(Z)
// excludes the open disks; an unsafe point is proved inside only when proved
// outside every one of them too.
DataCheckResult CheckData(const MapEnclosure& enclosure, const Normalization& normalization,
                          const Eigen::Vector2d& center, double radius, const LabelledData& data,
                          const std::vector<SphereWorldDisk>& disks = {});

}  // namespace diffeocert::verify
