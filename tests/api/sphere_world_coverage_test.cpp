// The proved coverage of the shipped sphere-world model (models/room-sphere-world,
// examples/room_pillars.geojson, 3 disks) against an independent dense grid:
// points of X_safe whose image g(x) lies in the ball and outside every
// certified disk (as scripts/check-sphere-world-margins.py samples, here with
// the certificate's own disks and radius).
#include <gtest/gtest.h>

#include <diffeocert/api/certify_job.h>
#include <diffeocert/geometry/safe_set.h>
#include <diffeocert/src/load_map.h>
#include <diffeocert/src/normalization.h>

namespace diffeocert::api {
namespace {

const std::string kSource = DIFFEOCERT_SOURCE_DIR;

Eigen::Vector2d Vec(const nlohmann::json& j) { return {j[0].get<double>(), j[1].get<double>()}; }

TEST(SphereWorldCoverageTest, RoomModelBracketHoldsTheDenseGridShare) {
  CertifyJob job;
  job.model = kSource + "/models/room-sphere-world.safetensors";
  job.property.safe_set = SafeSetSource::Guess(kSource + "/examples/room_pillars.geojson");
  job.run_search = false;
  job.figures = false;
  job.compare_gradient_flows = false;
  const CertifyOutcome out = RunCertify(job);
  const nlohmann::json& j = out.certificate;
  ASSERT_EQ(j.at("verdict"), "certified") << j.at("explanation");
  const nlohmann::json& cov = j.at("properties").at("coverage");
  ASSERT_EQ(cov.at("status"), "certified") << cov.dump();
  EXPECT_NE(cov.at("statement").get<std::string>().find("X' = g^{-1}(Z)"), std::string::npos);
  const double lo = cov.at("proved").at("lower").get<double>(), hi = cov.at("proved").at("upper").get<double>();
  EXPECT_LT(hi - lo, 1e-6);
  // The min_coverage gate decides on this bracket (0.9731...).
  for (const auto& [limit, status] : {std::pair{0.973, "certified"}, std::pair{0.9732, "violated"}}) {
    nlohmann::json gated = j;
    Gates gates;
    gates.min_coverage = limit;
    ApplyGates(gates, &gated);
    EXPECT_EQ(gated.at("properties").at("gate_min_coverage").at("status"), status) << limit;
  }

  const geometry::SafeSet set = geometry::SafeSet::ReadFile(kSource + "/examples/room_pillars.geojson");
  const auto map = LoadMap(job.model);
  const nlohmann::json& nj = j.at("normalization");
  const Normalization norm = Normalization::FromLists(nj.at("scale").get<std::vector<double>>(),
                                                      nj.at("offset").get<std::vector<double>>(), 2);
  const Eigen::Vector2d c0 = Vec(j.at("center"));
  const double R = j.at("radius").get<double>();
  std::vector<std::pair<Eigen::Vector2d, double>> disks;
  for (const auto& d : j.at("properties").at("sphere_world").at("disks"))
    disks.emplace_back(Vec(d.at("center")), d.at("radius").get<double>());
  ASSERT_EQ(disks.size(), 3u);
  // Cell centres of an h-grid: the count errs by the cells X''s boundary
  // crosses, which runs along X_safe's rings (coverage near 1, each hole's
  // ring mapped just inside its disk): about perimeter * h / 2 in area.
  const double h = 0.01;
  const geometry::Box box = set.BoundingBox();
  int64_t in = 0;
  double perimeter = 0;
  for (const auto& e : set.BoundaryEdges()) perimeter += (e.b - e.a).norm();
  for (double y = box.lo.y() + h / 2; y < box.hi.y(); y += h) {
    std::vector<Eigen::Vector2d> row;
    for (double x = box.lo.x() + h / 2; x < box.hi.x(); x += h)
      if (set.ContainsInterior(Eigen::Vector2d(x, y))) row.emplace_back(x, y);
    if (row.empty()) continue;
    PointBatch w(2, static_cast<Eigen::Index>(row.size())), z;
    for (size_t k = 0; k < row.size(); ++k) w.col(static_cast<Eigen::Index>(k)) = row[k];
    map->Evaluate(norm.ToModel(w), &z);
    for (Eigen::Index k = 0; k < z.cols(); ++k) {
      const Eigen::Vector2d zk = z.col(k);
      bool ok = (zk - c0).norm() < R;
      for (const auto& [c, rho] : disks) ok = ok && (zk - c).norm() > rho;
      in += ok;
    }
  }
  const double grid = static_cast<double>(in) * h * h / set.Area();
  const double err = perimeter * h / 2 / set.Area();
  RecordProperty("grid_share", std::to_string(grid));
  std::cout << "proved [" << lo << ", " << hi << "], grid " << grid << " +- " << err << "\n";
  EXPECT_LE(lo, grid + err);
  EXPECT_GE(hi, grid - err);
}

}  // namespace
}  // namespace diffeocert::api
