// The sphere-world certificate (verify/sphere_world_certificate.h) against
// independent sources: the campaign's long-double exact restriction of relu
// BiLipNets (tests/support/soundness_campaign.h; the maximum of |g - c_i| over
// a ring is the larger end of its best linear piece), the shear map's closed
// form sampled densely in long double, and planted violations that must be
// caught: a ring whose image leaves its disk by 1e-6 is violated with a
// witness that re-evaluates outside the disk, by 1e-9 never certified.
#include <gtest/gtest.h>

#include <cmath>
#include <iomanip>
#include <sstream>

#include "tests/support/soundness_campaign.h"
#include <diffeocert/src/bilipnet.h>
#include <diffeocert/src/error.h>
#include <diffeocert/src/shear_map.h>
#include <diffeocert/verify/certificate.h>

namespace diffeocert::verify {
namespace {

using LD = long double;
using Vec2L = Eigen::Matrix<LD, 2, 1>;
using campaign::LongDoubleNet;

geometry::Ring Square(double x0, double y0, double x1, double y1, bool clockwise) {
  geometry::Ring r;
  r.vertices = {{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}};
  if (clockwise) std::reverse(r.vertices.begin(), r.vertices.end());
  return r;
}

// [-4, 4]^2 with square holes.
geometry::SafeSet Annulus(const std::vector<geometry::Ring>& holes) {
  return geometry::SafeSet::FromPolygons({geometry::PolygonWithHoles{Square(-4, -4, 4, 4, false), holes}}, "annulus");
}

// A BiLipNet close to an isometry: every monotone layer has mu = 1 and
// nu = 1.05, so 1 <= |g(x) - g(y)| / |x - y| <= 1.05^depth.
BiLipNetParams NearIsometry(uint64_t seed, int depth, int width) {
  campaign::Rng rng(seed);
  campaign::ModelSpec spec;
  spec.depth = depth;
  spec.units = {width};
  spec.dtype = "F64";
  BiLipNetParams p = campaign::RandomBiLipNet(spec, rng);
  for (auto& m : p.mon) {
    m.logmu = 0;
    m.logtau = std::log(1.05);
  }
  return campaign::ThroughSafetensors(p, "F64");
}

Vec2L L(const Eigen::Vector2d& v) { return v.cast<LD>(); }

// The independent maximum of |g - c| over a ring (exact long-double restriction).
LD IndependentRingMax(const LongDoubleNet& g, const geometry::SafeSet& set, int polygon, int hole,
                      const Eigen::Vector2d& c) {
  LD best = 0;
  for (const auto& e : set.BoundaryEdges())
    if (e.polygon == polygon && e.ring == hole + 1) best = std::max(best, g.MaxDistanceOnSegment(L(e.a), L(e.b), L(c)));
  return best;
}

Eigen::Vector2d MeanImage(const DiffeoMap& g, const geometry::Ring& ring) {
  Eigen::Vector2d s = Eigen::Vector2d::Zero();
  for (const auto& v : ring.vertices) s += g.Evaluate(Eigen::VectorXd(v));
  return s / static_cast<double>(ring.vertices.size());
}

struct ReluAnnulus {
  std::unique_ptr<BiLipNet> net;
  std::unique_ptr<LongDoubleNet> exact;
  geometry::SafeSet set = Annulus({Square(1.2, -0.3, 1.8, 0.3, true)});
  Eigen::Vector2d c_i;
  LD ring_max = 0;  // independent max over the hole ring of |g - c_i|
  LD exterior = 0;  // independent min over the outer ring of |g - c_0|
  Eigen::Vector2d c0;
  explicit ReluAnnulus(uint64_t seed) {
    const BiLipNetParams p = NearIsometry(seed, 2, 8);
    net = std::make_unique<BiLipNet>(p);
    exact = std::make_unique<LongDoubleNet>(p);
    c_i = MeanImage(*net, set.polygons()[0].holes[0]);
    ring_max = IndependentRingMax(*exact, set, 0, 0, c_i);
    c0 = net->Evaluate(Eigen::VectorXd(Eigen::Vector2d(0, 0)));
    const geometry::SafeSet outer = Annulus({});
    exterior = campaign::IndependentClearance(*exact, outer, Normalization::Identity(2), c0);
  }
  CertifyRequest Request(std::optional<double> radius, double rho, bool minimal) const {
    CertifyRequest q;
    q.map = net.get();
    q.safe_set = &set;
    q.normalization = Normalization::Identity(2);
    q.center_point_world = Eigen::Vector2d(0, 0);
    q.radius = radius;
    q.clearance.run_search = false;
    q.measure_coverage = false;
    q.certify_local_constants = false;
    q.compare_gradient_flows = false;
    SphereWorldRequest s;
    s.world.disks.push_back({c_i, rho, Eigen::Vector2d(1.5, 0)});
    s.minimal_radii = minimal;
    s.source = "test";
    q.sphere_world = s;
    return q;
  }
};

TEST(SphereWorldCertificateTest, ReluAnnulusRadiusMaxBracketsTheIndependentBounds) {
  for (const uint64_t seed : {11u, 12u, 13u}) {
    const ReluAnnulus a(seed);
    const Certificate c = Certify(a.Request(std::nullopt, 1.0, true));
    ASSERT_TRUE(c.sphere_world) << seed;
    EXPECT_EQ(c.verdict, Verdict::kCertified) << seed << ": " << c.explanation;
    // (1) over the outer ring only: the hole ring maps well inside the ball.
    EXPECT_LE(static_cast<LD>(c.clearance.lower_bound), a.exterior);
    EXPECT_GE(static_cast<LD>(c.clearance.upper_bound), a.exterior);
    EXPECT_LT(a.exterior - c.clearance.lower_bound, 1e-12L * a.exterior);
    EXPECT_GT(c.radius, 3.9);  // mu = 1: at least the distance 4 from (0, 0) to the outer ring
    // (2): the smallest certified radius, strictly above the maximum, tight.
    const SphereDiskResult& d = c.sphere_world->disks[0];
    EXPECT_GT(static_cast<LD>(d.disk.radius), a.ring_max) << seed;
    EXPECT_LT(static_cast<LD>(d.disk.radius) - a.ring_max, 1e-12L) << seed;
    EXPECT_LE(static_cast<LD>(d.ring.lower), a.ring_max);
    EXPECT_GE(static_cast<LD>(d.ring.upper), a.ring_max);
    EXPECT_NEAR(d.ring.witness_value, static_cast<double>(a.ring_max), 1e-12);
    EXPECT_EQ(d.inside.status, Verdict::kCertified);
    EXPECT_EQ(c.sphere_world->disjoint.status, Verdict::kCertified) << c.sphere_world->disjoint.detail;
    EXPECT_GT(d.ball_margin, 0);
    EXPECT_GT(d.center_margin, 0);
  }
}

TEST(SphereWorldCertificateTest, ReluAnnulusPlantedRingViolationsAreCaught) {
  const ReluAnnulus a(21);
  const double M = static_cast<double>(a.ring_max);
  const double R = static_cast<double>(a.exterior) * (1 - 1e-6);
  {  // the ring leaves its disk by 1e-6: violated, with a witness outside the disk
    const Certificate c = Certify(a.Request(R, M - 1e-6, false));
    EXPECT_EQ(c.verdict, Verdict::kViolated) << c.explanation;
    const SphereDiskResult& d = c.sphere_world->disks[0];
    EXPECT_EQ(d.inside.status, Verdict::kViolated) << d.inside.detail;
    EXPECT_NE(c.explanation.find("ring point ("), std::string::npos) << c.explanation;
    // Re-evaluated independently at the witness (on the hole ring): outside the disk.
    EXPECT_GT((a.exact->Evaluate(L(d.ring.witness_world)) - L(a.c_i)).norm(), static_cast<LD>(M - 1e-6));
    EXPECT_GT(d.ring.witness_value, M - 1e-6);
    EXPECT_EQ(a.set.DistanceToBoundary(d.ring.witness_world) < 1e-12, true);
    EXPECT_GE(std::abs(std::max(std::abs(d.ring.witness_world.x() - 1.5), std::abs(d.ring.witness_world.y())) - 0.3),
              0.0);
  }
  {  // by 1e-9: inconclusive or violated, never certified
    const Certificate c = Certify(a.Request(R, M - 1e-9, false));
    EXPECT_NE(c.verdict, Verdict::kCertified) << c.explanation;
    EXPECT_NE(c.sphere_world->disks[0].inside.status, Verdict::kCertified);
  }
  {  // inside by 1e-6: certified (the bound is tight)
    const Certificate c = Certify(a.Request(R, M + 1e-6, false));
    EXPECT_EQ(c.verdict, Verdict::kCertified) << c.explanation;
  }
  {  // R above the exterior's minimum by 1e-6: violated by today's clearance
    const Certificate c = Certify(a.Request(static_cast<double>(a.exterior) * (1 + 1e-6), M + 1e-6, false));
    EXPECT_EQ(c.verdict, Verdict::kViolated) << c.explanation;
  }
}

TEST(SphereWorldCertificateTest, AutoDisksTakeTheVertexImagesAndTheCertifiedMaximum) {
  const ReluAnnulus a(31);
  CertifyRequest q = a.Request(std::nullopt, 1.0, true);
  q.sphere_world->world.disks.clear();
  q.sphere_world->auto_disks = true;
  const Certificate c = Certify(q);
  EXPECT_EQ(c.verdict, Verdict::kCertified) << c.explanation;
  ASSERT_EQ(c.sphere_world->disks.size(), 1u);
  const SphereDiskResult& d = c.sphere_world->disks[0];
  EXPECT_NEAR((d.disk.center - a.c_i).norm(), 0, 1e-15);
  EXPECT_GT(static_cast<LD>(d.disk.radius), a.ring_max);
  EXPECT_EQ(HoleContaining(a.set, d.disk.hole_world).has_value(), true);
}

void ExpectRefused(const CertifyRequest& q, const std::string& what) {
  try {
    Certify(q);
    ADD_FAILURE() << "not refused: " << what;
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ExitCode::kDataError);
    EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
  }
}

TEST(SphereWorldCertificateTest, InvalidDisksAreRefusedWithTheReason) {
  const ReluAnnulus a(41);
  const double M = static_cast<double>(a.ring_max);
  {
    CertifyRequest q = a.Request(3.0, M + 1e-3, false);
    q.sphere_world->world.disks[0].hole_world = Eigen::Vector2d(-2, 0);  // a safe point, in no hole
    ExpectRefused(q, "test: sphere_world.disks[0]: hole_world (-2, 0) lies in no hole");
  }
  {
    CertifyRequest q = a.Request(3.0, M + 1e-3, false);
    q.sphere_world->world.disks.push_back({a.c_i + Eigen::Vector2d(0, 2), 0.1, Eigen::Vector2d(1.4, 0.1)});
    ExpectRefused(q, "sphere_world.disks[1]: hole_world (1.4, 0.1) lies in the same hole as disks[0]");
  }
  {
    // Two holes, their disks overlapping by 0.01.
    geometry::SafeSet two = Annulus({Square(1.2, -0.3, 1.8, 0.3, true), Square(-1.8, -0.3, -1.2, 0.3, true)});
    CertifyRequest q = a.Request(3.0, 1.0, false);
    q.safe_set = &two;
    q.center_point_world = Eigen::Vector2d(0, 2);
    q.sphere_world->world.disks = {{Eigen::Vector2d(1, 0), 1.005, Eigen::Vector2d(1.5, 0)},
                                   {Eigen::Vector2d(-1, 0), 1.005, Eigen::Vector2d(-1.5, 0)}};
    ExpectRefused(q, "disk 0 and disk 1 overlap");
  }
  {  // a disk that reaches beyond the given ball
    CertifyRequest q = a.Request(1.6, M + 1e-3, false);
    ExpectRefused(q, "disk 0 is not inside the ball");
  }
  {  // the ball's centre inside the disk
    CertifyRequest q = a.Request(3.0, 1.6, false);
    ExpectRefused(q, "the ball's centre lies in disk 0");
  }
  {  // radius max: containment is decided after the proof, inconclusive with the reason
    CertifyRequest q = a.Request(std::nullopt, 1.0, false);
    q.sphere_world->world.disks[0].radius = 3.5;
    q.sphere_world->world.disks[0].center = a.c0 + Eigen::Vector2d(3.6, 0);
    const Certificate c = Certify(q);
    EXPECT_EQ(c.verdict, Verdict::kInconclusive) << c.explanation;
    EXPECT_NE(c.explanation.find("disk 0 is not inside the ball"), std::string::npos) << c.explanation;
    // It names where R comes from: the exterior point nearest the centre in z.
    const BoundaryWitness& w = c.clearance.witness;
    std::ostringstream at;
    at << std::setprecision(17) << "(R is set by the boundary point (" << w.x_world.x() << ", " << w.x_world.y() << ")";
    EXPECT_NE(c.explanation.find(at.str()), std::string::npos) << c.explanation;
    EXPECT_GE(w.value, c.clearance.lower_bound);
    EXPECT_LE(w.value, c.clearance.upper_bound);
  }
}

// The shear map (closed form, no exact pieces): bisection of Taylor pieces.
LD ShearPhi(LD x) { return (2 * std::sin(x) + std::cos(5 * x) - 3 * x) * x; }
Vec2L ShearG(const Vec2L& x) { return Vec2L(x.x(), x.y() + ShearPhi(x.x())); }

geometry::Ring ShearPreimageCircle(const Eigen::Vector2d& c, double r, int n, bool clockwise) {
  ShearMap g;
  geometry::Ring ring;
  for (int k = 0; k < n; ++k) {
    const double th = 2 * M_PI * k / n * (clockwise ? -1 : 1);
    ring.vertices.push_back(
        g.Inverse(PointBatch(Eigen::Vector2d(c.x() + r * std::cos(th), c.y() + r * std::sin(th)))).col(0));
  }
  return ring;
}

// Dense sampling of the closed form (long double), refined around the best sample.
LD ShearRingMax(const geometry::SafeSet& set, const Eigen::Vector2d& c) {
  LD best = 0;
  for (const auto& e : set.BoundaryEdges()) {
    if (e.ring != 1) continue;
    const Vec2L a = L(e.a), d = L(e.b) - L(e.a);
    auto f = [&](LD t) { return (ShearG(a + t * d) - L(c)).norm(); };
    int n = 2000;
    LD bt = 0, bv = -1;
    for (int k = 0; k <= n; ++k)
      if (f(LD(k) / n) > bv) bv = f(LD(k) / n), bt = LD(k) / n;
    for (int k = -1000; k <= 1000; ++k) {
      const LD t = std::clamp(bt + LD(k) / (1000.0L * n), 0.0L, 1.0L);
      bv = std::max(bv, f(t));
    }
    best = std::max(best, bv);
  }
  return best;
}

TEST(SphereWorldCertificateTest, ShearAnnulusRingMaximumByBranchAndBound) {
  ShearMap g;
  geometry::PolygonWithHoles p;
  p.outer = ShearPreimageCircle({0, 0}, 3.0, 96, false);
  p.holes = {ShearPreimageCircle({1.5, 0}, 0.3, 48, true)};
  const geometry::SafeSet set = geometry::SafeSet::FromPolygons({p}, "shear-annulus");
  const Eigen::Vector2d ci(1.5, 0);
  const LD M = ShearRingMax(set, ci);
  EXPECT_NEAR(static_cast<double>(M), 0.3, 1e-2);  // the vertices lie on the circle of radius 0.3
  EXPECT_GE(M, 0.3L - 1e-15L);
  const Eigen::Vector2d inside_hole = g.Inverse(PointBatch(ci)).col(0);
  auto request = [&](std::optional<double> radius, double rho, bool minimal) {
    CertifyRequest q;
    q.map = &g;
    q.safe_set = &set;
    q.normalization = Normalization::Identity(2);
    q.center = Eigen::Vector2d(0, 0);
    q.radius = radius;
    q.clearance.run_search = false;
    q.measure_coverage = false;
    q.certify_local_constants = false;
    q.compare_gradient_flows = false;
    SphereWorldRequest s;
    s.world.disks.push_back({ci, rho, inside_hole});
    s.minimal_radii = minimal;
    s.source = "shear";
    q.sphere_world = s;
    return q;
  };
  const double m = static_cast<double>(M);
  {
    const Certificate c = Certify(request(2.8, m - 1e-6, false));
    EXPECT_EQ(c.verdict, Verdict::kViolated) << c.explanation;
    const SphereDiskResult& d = c.sphere_world->disks[0];
    EXPECT_GT((ShearG(L(d.ring.witness_world)) - L(ci)).norm(), static_cast<LD>(m - 1e-6));
  }
  EXPECT_NE(Certify(request(2.8, m - 1e-9, false)).verdict, Verdict::kCertified);
  {
    const Certificate c = Certify(request(2.8, m + 1e-6, false));
    EXPECT_EQ(c.verdict, Verdict::kCertified) << c.explanation;
  }
  {
    const Certificate c = Certify(request(std::nullopt, 1, true));
    EXPECT_EQ(c.verdict, Verdict::kCertified) << c.explanation;
    const double rho = c.sphere_world->disks[0].disk.radius;
    EXPECT_GT(static_cast<LD>(rho), M);
    EXPECT_LT(static_cast<LD>(rho) - M, 1e-8L);
    EXPECT_GT(c.radius, 2.8);
    EXPECT_LT(c.radius, 3.0);
  }
}

// The share of X_safe that X' = g^{-1}(B(c0, R)) minus g^{-1}(D) covers, by a
// dense grid of cell centres (g evaluated at each): independent of the region
// enumeration. `length`: a bound of the length of X''s boundary curves; the
// grid errs by at most about length * h in area.
double GridCoverage(const DiffeoMap& g, const geometry::SafeSet& set, const Eigen::Vector2d& c0, double R,
                    const std::vector<SphereWorldDisk>& disks, double h) {
  const geometry::Box box = set.BoundingBox();
  std::vector<Eigen::Vector2d> pts;
  for (double y = box.lo.y() + h / 2; y < box.hi.y(); y += h)
    for (double x = box.lo.x() + h / 2; x < box.hi.x(); x += h)
      if (set.ContainsInterior(Eigen::Vector2d(x, y))) pts.emplace_back(x, y);
  PointBatch x(2, static_cast<Eigen::Index>(pts.size())), z;
  for (size_t k = 0; k < pts.size(); ++k) x.col(static_cast<Eigen::Index>(k)) = pts[k];
  g.Evaluate(x, &z);
  int64_t in = 0;
  for (Eigen::Index k = 0; k < z.cols(); ++k) {
    const Eigen::Vector2d zk = z.col(k);
    bool ok = (zk - c0).norm() < R;
    for (const auto& d : disks) ok = ok && (zk - d.center).norm() > d.radius;
    in += ok;
  }
  return static_cast<double>(in) * h * h / set.Area();
}

TEST(SphereWorldCertificateTest, ReluAnnulusCoverageBracketHoldsTheDenseGridShare) {
  const ReluAnnulus a(20261225);
  CertifyRequest q = a.Request(std::nullopt, 1.0, true);
  q.measure_coverage = true;
  q.certify_local_constants = true;
  q.local_constants.velocity_pair_search = false;
  const Certificate c = Certify(q);
  ASSERT_EQ(c.verdict, Verdict::kCertified) << c.explanation;
  ASSERT_TRUE(c.coverage && c.coverage->proved);
  const ProvedCoverage& p = *c.coverage->proved;
  EXPECT_FALSE(c.coverage->polygon);  // the polygon would be g^{-1}(B)'s
  const SphereWorldDisk& d = c.sphere_world->disks[0].disk;
  const double h = 0.005;
  const double grid = GridCoverage(*a.net, a.set, c.center, c.radius, {d}, h);
  // Boundary length <= Lip(g^{-1}) 2 pi (R + rho), Lip(g^{-1}) <= 1 (each layer expands).
  const double err = 2 * M_PI * (c.radius + d.radius) * h / a.set.Area();
  EXPECT_LE(p.lower, grid + err);
  EXPECT_GE(p.upper, grid - err);
  EXPECT_LT(p.upper - p.lower, 1e-6);
  // The disk's preimage is not counted: the ball's own bracket lies a disk's area higher.
  const ProvedCoverage& ball = *c.local_constants->coverage;
  EXPECT_GT(ball.area_lower - p.area_upper, M_PI * d.radius * d.radius / std::pow(1.05, 4));
}

TEST(SphereWorldCertificateTest, ShearAnnulusCoverageIsTheClosedForm) {
  ShearMap g;
  geometry::PolygonWithHoles poly;
  poly.outer = ShearPreimageCircle({0, 0}, 3.0, 96, false);
  poly.holes = {ShearPreimageCircle({1.5, 0}, 0.3, 48, true)};
  const geometry::SafeSet set = geometry::SafeSet::FromPolygons({poly}, "shear-annulus");
  const Eigen::Vector2d ci(1.5, 0);
  CertifyRequest q;
  q.map = &g;
  q.safe_set = &set;
  q.normalization = Normalization::Identity(2);
  q.center = Eigen::Vector2d(0, 0);
  q.radius = 2.8;
  q.clearance.run_search = false;
  q.compare_gradient_flows = false;
  q.local_constants.velocity_pair_search = false;
  SphereWorldRequest s;
  s.world.disks.push_back({ci, 0.31, g.Inverse(PointBatch(ci)).col(0)});
  s.source = "shear";
  q.sphere_world = s;
  const Certificate c = Certify(q);
  ASSERT_EQ(c.verdict, Verdict::kCertified) << c.explanation;
  ASSERT_TRUE(c.coverage && c.coverage->proved);
  const ProvedCoverage& p = *c.coverage->proved;
  // det G = 1: area(X') = pi (R^2 - rho^2) exactly.
  const LD area = static_cast<LD>(M_PI) * (2.8L * 2.8L - 0.31L * 0.31L);
  EXPECT_LE(static_cast<LD>(p.area_lower), area);
  EXPECT_GE(static_cast<LD>(p.area_upper), area);
  EXPECT_LT(p.area_upper - p.area_lower, 1e-12);
  const LD share = area / static_cast<LD>(set.Area());
  EXPECT_NEAR(static_cast<double>(share), p.lower, 1e-9);
  EXPECT_NEAR(static_cast<double>(share), p.upper, 1e-9);
  // Independently, the grid count agrees (h = 0.005, boundary length <= (1 + max|phi'|) 2 pi (R + rho)).
  const double grid = GridCoverage(g, set, c.center, 2.8, {s.world.disks[0]}, 0.005);
  EXPECT_NEAR(grid, static_cast<double>(share), 0.01);
}

// The campaign's kind (tests/support/soundness_campaign.h,
// RunSphereWorldCampaign): random small BiLipNets, a random square hole, radii
// 1e-6 and 1e-9 below and 1e-6 above the independent maximum. No false
// certificate, every witness outside its disk, bounds that bracket the maximum.
TEST(SphereWorldCertificateTest, CampaignHoleRingsNoFalseCertificate) {
  const campaign::SphereWorldCampaignSummary s = campaign::RunSphereWorldCampaign(20261225, 24);
  for (const std::string& f : s.failures) ADD_FAILURE() << f;
  EXPECT_TRUE(s.ok());
  EXPECT_EQ(s.runs, 72);
  EXPECT_EQ(s.false_certificates, 0);
  EXPECT_EQ(s.bad_witnesses, 0);
  EXPECT_EQ(s.bracket_failures, 0);
  EXPECT_GE(s.caught, 22);            // the planted 1e-6 violations are caught
  EXPECT_GE(s.certified_inside, 22);  // ... and the rings 1e-6 inside their disks certified
}

}  // namespace
}  // namespace diffeocert::verify
