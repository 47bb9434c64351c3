// The report's figures of a sphere-world certificate (issue 26): the shipped
// room model (models/room-sphere-world, examples/room_pillars.property.yaml, 3
// disks) certified as `certify --property ... --html` does, its figures parsed
// back from the SVG. Independent sources: the certificate's JSON (the disks'
// centres and radii, R, c), the model re-evaluated at the holes' vertices and
// at the drawn preimage points, and the safe set's own rings. A certificate
// without disks renders byte for byte as before this change (SHA-256 of the
// shipped corridor certificate's figures and HTML, taken on the code before).
#include <gtest/gtest.h>

#include <cctype>
#include <cmath>
#include <cstdlib>
#include <string>
#include <vector>

#include "tests/reports/report_test_support.h"
#include <diffeocert/api/certify_job.h>
#include <diffeocert/api/property_file.h>
#include <diffeocert/geometry/safe_set.h>
#include <diffeocert/reports/figures.h>
#include <diffeocert/reports/html_report.h>
#include <diffeocert/src/file_io.h>
#include <diffeocert/src/load_map.h>
#include <diffeocert/src/normalization.h>
#include <diffeocert/src/sha256.h>

namespace diffeocert::reports {
namespace {

const std::string kSource = DIFFEOCERT_SOURCE_DIR;
// RenderHtml of examples/corridor.certificate.json before sphere worlds were drawn.
const char* kCorridorHtmlBefore = "e3daec05c3d4f9e3251c4c5ff2431973f8e91523093d4b90b50cd507729a7598";

using Vec2 = Eigen::Vector2d;
Vec2 V(const nlohmann::json& j) { return {j[0].get<double>(), j[1].get<double>()}; }

api::CertifyOutcome CertifyRoom(std::optional<double> radius, bool figures) {
  const api::PropertyFile pf = api::ReadPropertyFile(kSource + "/examples/room_pillars.property.yaml");
  api::CertifyJob job;
  job.model = kSource + "/models/room-sphere-world.safetensors";
  job.property = pf.spec;
  if (radius) {
    job.property.radius_max = false;
    job.property.radius = radius;
    job.measure_local_bounds = false;
  }
  job.property_path = pf.path;
  job.property_sha256 = pf.sha256;
  job.run_search = false;
  job.figures = figures;
  job.compare_gradient_flows = false;
  job.reproducible = true;
  return api::RunCertify(job);
}

const nlohmann::json& RoomCertificate() {
  static const nlohmann::json j = CertifyRoom(std::nullopt, true).certificate;
  return j;
}

const Figure* Named(const std::vector<Figure>& figures, const std::string& name) {
  for (const auto& f : figures)
    if (f.name == name) return &f;
  return nullptr;
}

// Elements are found by hand: std::regex recurses per character and
// overflows the stack on a path of thousands of points.
// The value of `attr` in each <tag class="css_class" ...> element.
std::vector<std::string> AttributeOf(const std::string& svg, const std::string& tag, const std::string& css_class,
                                     const std::string& attr) {
  std::vector<std::string> out;
  const std::string open = "<" + tag + " class=\"" + css_class + "\"";
  for (std::size_t at = svg.find(open); at != std::string::npos; at = svg.find(open, at + 1)) {
    const std::size_t close = svg.find('>', at);
    const std::size_t a = svg.find(" " + attr + "=\"", at);
    if (a == std::string::npos || a > close) continue;
    const std::size_t from = a + attr.size() + 3;
    out.push_back(svg.substr(from, svg.find('"', from) - from));
  }
  return out;
}
std::vector<double> NumbersIn(const std::string& text) {
  std::vector<double> v;
  const char* p = text.c_str();
  while (*p) {
    if (std::isdigit(static_cast<unsigned char>(*p)) || *p == '-' || *p == '.') {
      char* end = nullptr;
      v.push_back(std::strtod(p, &end));
      p = end;
    } else {
      ++p;
    }
  }
  return v;
}
std::vector<Vec2> Points(const std::string& text) {  // "x,y x,y" or "Mx y Lx y"
  const std::vector<double> v = NumbersIn(text);
  std::vector<Vec2> out;
  for (std::size_t i = 0; i + 1 < v.size(); i += 2) out.emplace_back(v[i], v[i + 1]);
  return out;
}

struct Ellipse {
  double cx, cy, rx, ry;
};
std::vector<Ellipse> Ellipses(const std::string& svg, const std::string& css_class) {
  const auto cx = AttributeOf(svg, "ellipse", css_class, "cx"), cy = AttributeOf(svg, "ellipse", css_class, "cy"),
             rx = AttributeOf(svg, "ellipse", css_class, "rx"), ry = AttributeOf(svg, "ellipse", css_class, "ry");
  std::vector<Ellipse> out;
  for (std::size_t i = 0; i < cx.size() && i < cy.size() && i < rx.size() && i < ry.size(); ++i)
    out.push_back({std::stod(cx[i]), std::stod(cy[i]), std::stod(rx[i]), std::stod(ry[i])});
  return out;
}
std::vector<std::vector<Vec2>> Polylines(const std::string& svg, const std::string& css_class) {
  std::vector<std::vector<Vec2>> out;
  for (const std::string& pts : AttributeOf(svg, "polyline", css_class, "points")) out.push_back(Points(pts));
  return out;
}
// The subpaths ("M ... Z") of the first <path class="css_class">.
std::vector<std::vector<Vec2>> Subpaths(const std::string& svg, const std::string& css_class) {
  std::vector<std::vector<Vec2>> out;
  const auto d = AttributeOf(svg, "path", css_class, "d");
  if (d.empty()) return out;
  for (std::size_t at = d[0].find('M'); at != std::string::npos; at = d[0].find('M', at + 1))
    out.push_back(Points(d[0].substr(at, d[0].find('Z', at) - at)));
  return out;
}
bool Inside(const std::vector<Vec2>& ring, const Vec2& p) {  // even-odd crossing test
  bool in = false;
  for (std::size_t i = 0, j = ring.size() - 1; i < ring.size(); j = i++)
    if ((ring[i].y() > p.y()) != (ring[j].y() > p.y()) &&
        p.x() < ring[j].x() + (p.y() - ring[j].y()) * (ring[i].x() - ring[j].x()) / (ring[i].y() - ring[j].y()))
      in = !in;
  return in;
}

struct Room {
  std::unique_ptr<DiffeoMap> map;
  Normalization norm;
  geometry::SafeSet set;
  Vec2 g(const Vec2& x) const {
    PointBatch w(2, 1), z;
    w.col(0) = x;
    map->Evaluate(norm.ToModel(w), &z);
    return z.col(0);
  }
};
Room LoadRoom(const nlohmann::json& c) {
  const nlohmann::json& nj = c.at("normalization");
  return {LoadMap(kSource + "/models/room-sphere-world.safetensors"),
          Normalization::FromLists(nj.at("scale").get<std::vector<double>>(),
                                   nj.at("offset").get<std::vector<double>>(), 2),
          geometry::SafeSet::ReadFile(kSource + "/examples/room_pillars.geojson")};
}

TEST(SphereWorldFiguresTest, ZSpaceDrawsEveryDiskAndEachHoleRingImageInsideIt) {
  const nlohmann::json& c = RoomCertificate();
  ASSERT_EQ(c.at("verdict"), "certified") << c.at("explanation");
  const nlohmann::json& disks = c.at("properties").at("sphere_world").at("disks");
  ASSERT_EQ(disks.size(), 3u);
  const std::vector<Figure> figures = RenderFigures(c);
  const Figure* z = Named(figures, "zspace");
  ASSERT_NE(z, nullptr);
  EXPECT_NE(z->title.find("sphere world Z = B(c, R) minus the disks"), std::string::npos) << z->title;

  // Pixels from the ball: its circle's centre is c, its radius R (equal aspect).
  const std::vector<Ellipse> ball = Ellipses(z->svg, "ball");
  ASSERT_EQ(ball.size(), 1u);
  const Vec2 c0 = V(c.at("center"));
  const double R = c.at("radius").get<double>();
  const double scale = ball[0].rx / R;  // pixels per z unit
  EXPECT_NEAR(ball[0].ry, ball[0].rx, 0.011);
  auto px = [&](const Vec2& p) {
    return Vec2(ball[0].cx + scale * (p.x() - c0.x()), ball[0].cy - scale * (p.y() - c0.y()));
  };
  auto zof = [&](const Vec2& q) {
    return Vec2(c0.x() + (q.x() - ball[0].cx) / scale, c0.y() - (q.y() - ball[0].cy) / scale);
  };
  // 2-decimal pixels: 0.005 px per number, and the scale's own 0.005 / rx.
  const double tol_px = 0.011 + 0.01 * std::max(ball[0].cx, ball[0].cy) / ball[0].rx;

  const std::vector<Ellipse> drawn = Ellipses(z->svg, "disk");
  ASSERT_EQ(drawn.size(), disks.size());
  for (std::size_t i = 0; i < disks.size(); ++i) {
    const Vec2 ci = V(disks[i].at("center"));
    const double rho = disks[i].at("radius").get<double>();
    EXPECT_NEAR(drawn[i].cx, px(ci).x(), tol_px) << "disk " << i;
    EXPECT_NEAR(drawn[i].cy, px(ci).y(), tol_px) << "disk " << i;
    EXPECT_NEAR(drawn[i].rx, scale * rho, tol_px) << "disk " << i;
    EXPECT_NEAR(drawn[i].ry, scale * rho, tol_px) << "disk " << i;
  }

  // One green ring image per disk, in the order of figures.sphere_world.disks,
  // every drawn point within its disk (up to the pixels' rounding).
  const std::vector<std::vector<Vec2>> rings = Polylines(z->svg, "ring-image");
  ASSERT_EQ(rings.size(), disks.size());
  EXPECT_EQ(Polylines(z->svg, "boundary-image").size(), 1u);  // the outer ring, black
  const nlohmann::json& fd = c.at("figures").at("sphere_world").at("disks");
  const Room room = LoadRoom(c);
  for (std::size_t i = 0; i < disks.size(); ++i) {
    const int ring = fd[i].at("ring").get<int>();
    // The image curves are drawn in ring order; ring 0 is the outer ring.
    const std::vector<Vec2>& curve = rings[static_cast<std::size_t>(ring - 1)];
    const int disk = fd[i].at("disk").get<int>();
    const Vec2 ci = V(disks[disk].at("center"));
    const double rho = disks[disk].at("radius").get<double>();
    ASSERT_GT(curve.size(), 20u);
    double worst = 0;
    for (const Vec2& q : curve) worst = std::max(worst, (zof(q) - ci).norm() - rho);
    EXPECT_LE(worst, tol_px / scale) << "disk " << i;
    // The model at the hole's vertices: strictly inside the disk in double,
    // and drawn where the figure says.
    const nlohmann::json& hole = disks[disk].at("hole");
    const auto& ringpts =
        room.set.polygons()[hole.at("polygon").get<std::size_t>()].holes[hole.at("hole").get<std::size_t>()].vertices;
    ASSERT_GE(ringpts.size(), 4u);
    for (std::size_t k = 0; k < ringpts.size(); k += std::max<std::size_t>(1, ringpts.size() / 5)) {
      const Vec2 zk = room.g(ringpts[k]);
      EXPECT_LT((zk - ci).norm(), rho) << "disk " << disk << " vertex " << k;
      double nearest = INFINITY;
      for (const Vec2& q : curve) nearest = std::min(nearest, (q - px(zk)).norm());
      EXPECT_LT(nearest, 0.02) << "disk " << disk << " vertex " << k << ": g(vertex) is not on the drawn curve";
    }
    EXPECT_LE(fd[i].at("ring_max_sampled").get<double>(), rho * (1 + 1e-6));
  }
  // The trajectories follow shortest z-paths around the disks: no drawn z-path
  // point inside a disk.
  for (const auto& t : c.at("figures").at("trajectories")) {
    ASSERT_EQ(t.at("z_path"), "shortest among the disks");
    for (const auto& p : t.at("z"))
      for (const auto& d : disks)
        EXPECT_GT((V(p) - V(d.at("center"))).norm(), d.at("radius").get<double>() * (1 - 1e-6));
  }
}

TEST(SphereWorldFiguresTest, WorldDrawsXPrimeWithAHoleAroundEachObstacle) {
  const nlohmann::json& c = RoomCertificate();
  const std::vector<Figure> figures = RenderFigures(c);
  const Figure* w = Named(figures, "world");
  ASSERT_NE(w, nullptr);
  EXPECT_EQ(w->title, "World space: the certified set X' = g^-1(Z) inside the safe set");
  EXPECT_NE(w->svg.find("X&#39; = g^-1(Z) = g^-1(B(c, R)) minus the g^-1(D_i)"), std::string::npos);  // legend
  EXPECT_EQ(w->svg.find("not certified"), std::string::npos);
  const nlohmann::json& disks = c.at("properties").at("sphere_world").at("disks");
  // X': the outline and one hole per disk, in one even-odd path.
  const auto x_prime = Subpaths(w->svg, "x-prime");
  ASSERT_EQ(x_prime.size(), 1 + disks.size());
  const auto safe = Subpaths(w->svg, "safe-set");  // the room's ring and its 3 holes, in pixels
  ASSERT_EQ(safe.size(), 4u);
  const auto holes = Polylines(w->svg, "disk-preimage");
  ASSERT_EQ(holes.size(), disks.size());
  const Room room = LoadRoom(c);
  for (std::size_t i = 0; i < disks.size(); ++i) {
    // g^-1(boundary of D_i) goes around its hole: every vertex of the hole inside
    // it (2% towards the hole's centre: the ring's maximum, at a vertex, touches it).
    const int h = disks[i].at("hole").at("hole").get<int>();
    const auto& hole = safe[static_cast<std::size_t>(h) + 1];
    Vec2 mid = Vec2::Zero();
    for (const Vec2& v : hole) mid += v / static_cast<double>(hole.size());
    for (const Vec2& v : hole)
      EXPECT_TRUE(Inside(holes[i], mid + 0.98 * (v - mid))) << "disk " << i << ": hole vertex (px) " << v.transpose();
    // ... and maps onto the disk's boundary (the model re-evaluated at a few stored points).
    const nlohmann::json& pre = c.at("figures").at("sphere_world").at("disks")[i].at("preimage_world");
    ASSERT_GT(pre.size(), 50u);
    const Vec2 ci = V(disks[i].at("center"));
    const double rho = disks[i].at("radius").get<double>();
    for (std::size_t k = 0; k < pre.size(); k += pre.size() / 7)
      EXPECT_NEAR((room.g(V(pre[k])) - ci).norm(), rho, 1e-4 * rho) << "disk " << i << " point " << k;
  }
  // The clearance figure leaves the disks' rings out (they are not outside the ball).
  const Figure* cl = Named(figures, "clearance");
  ASSERT_NE(cl, nullptr);
  EXPECT_NE(cl->caption.find("Rings 2, 3 and 4 (holes with a disk of the sphere world) are left out"),
            std::string::npos)
      << cl->caption;
  EXPECT_EQ(Polylines(cl->svg, "clearance").size(), 1u);
}

TEST(SphereWorldFiguresTest, AViolatedRunIsNotTitledCertified) {
  const nlohmann::json c = CertifyRoom(3.0, true).certificate;
  ASSERT_EQ(c.at("verdict"), "violated") << c.at("explanation");
  const std::vector<Figure> figures = RenderFigures(c);
  const Figure* w = Named(figures, "world");
  ASSERT_NE(w, nullptr);
  EXPECT_EQ(w->title, "World space: the safe set and g^-1(Z), not certified");
  EXPECT_EQ(w->svg.find("certified set"), std::string::npos);
  EXPECT_NE(w->svg.find("g^-1(Z) (not certified)"), std::string::npos);
  EXPECT_NE(Named(figures, "leak"), nullptr);
}

TEST(SphereWorldFiguresTest, FigureDataOnlyWhenAFigureIsRequested) {
  const nlohmann::json c = CertifyRoom(std::nullopt, false).certificate;
  ASSERT_EQ(c.at("verdict"), "certified");
  EXPECT_FALSE(c.contains("figures") && c.at("figures").contains("sphere_world")) << c.at("figures").dump(1);
  EXPECT_FALSE(c.contains("figures") && c.at("figures").contains("trajectories"));
}

// The shipped corridor certificate (no disks): its figures and its HTML report
// hash as they did before sphere worlds were drawn (taken on the code before).
TEST(SphereWorldFiguresTest, ACertificateWithoutDisksRendersAsBefore) {
  const nlohmann::json c = nlohmann::json::parse(ReadFileToString(kSource + "/examples/corridor.certificate.json"));
  const std::vector<std::pair<std::string, std::string>> before = {
      {"figure-world.svg", "1ba9136ab1a2b7cbce7de0e2d2b96065263fedcc87f4ff63e2867dd09930d49d"},
      {"figure-zspace.svg", "f97cfdd3fea767ab2f82509a7e5e5ada1a6419604db504f82ea720d4a3504874"},
      {"figure-clearance.svg", "1ef0659968fdb1c9510ef818f57821103ff24a5b3305fe11c41384ac5cb4688c"},
      {"figure-sigma-min.svg", "1535aeb070bdfc204016b17c3a906e265e6cc3d31ac23541e3cc0df1cafd6694"}};
  const std::vector<Figure> figures = RenderFigures(c, "figure");  // as report --figures writes them
  ASSERT_EQ(figures.size(), before.size());
  for (std::size_t i = 0; i < figures.size(); ++i) {
    EXPECT_EQ(figures[i].file, before[i].first);
    EXPECT_EQ(Sha256Hex(StandaloneSvg(figures[i])), before[i].second) << figures[i].file;
  }
  EXPECT_EQ(Sha256Hex(RenderHtml(c)), kCorridorHtmlBefore);
}

}  // namespace
}  // namespace diffeocert::reports
