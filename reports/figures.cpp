#include <diffeocert/reports/figures.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <optional>

#include <diffeocert/reports/report_util.h>
#include <diffeocert/reports/svg_plot.h>

namespace diffeocert::reports {

namespace {

using internal::Find;
using internal::FindPath;
using internal::FormatReadable;
using internal::NumberAt;
using internal::PointOf;
using internal::StringAt;
using svg::Point;
using svg::Shape;
using svg::Style;

// Colours (GitHub Primer palette: readable in print and for common colour blindness).
constexpr const char* kInk = "#1f2328";
constexpr const char* kSafeFill = "#dafbe1";
constexpr const char* kBlue = "#0969da";
constexpr const char* kTrainingPath = "#953800";
constexpr const char* kUnseenPath = "#8250df";
constexpr const char* kRed = "#cf222e";
constexpr const char* kGold = "#bf8700";
constexpr const char* kPurple = "#6639ba";
constexpr const char* kGreen = "#1a7f37";  // a hole's ring image, inside its disk

const nlohmann::json* FindPathOr(const nlohmann::json& c, std::initializer_list<const char*> keys) {
  static const nlohmann::json empty = nlohmann::json::object();
  const nlohmann::json* v = FindPath(c, keys);
  return v ? v : &empty;
}

Style Stroke(const std::string& color, double width, const std::string& dash = "") {
  Style s;
  s.stroke = color;
  s.stroke_width = width;
  s.dash = dash;
  return s;
}

Style Fill(const std::string& fill, double opacity = 1.0, const std::string& stroke = "none", double width = 1.5) {
  Style s;
  s.fill = fill;
  s.fill_opacity = opacity;
  s.stroke = stroke;
  s.stroke_width = width;
  return s;
}

std::vector<Point> PointList(const nlohmann::json* j) {
  std::vector<Point> out;
  if (!j || !j->is_array()) return out;
  for (const auto& e : *j)
    if (const auto p = PointOf(&e)) out.push_back(*p);
  return out;
}

// [[x,y],...] or [[[x,y],...], ...] -> curves.
std::vector<std::vector<Point>> CurveList(const nlohmann::json* j) {
  std::vector<std::vector<Point>> out;
  if (!j || !j->is_array() || j->empty()) return out;
  if ((*j)[0].is_array() && !(*j)[0].empty() && (*j)[0][0].is_array()) {
    for (const auto& c : *j) out.push_back(PointList(&c));
  } else {
    out.push_back(PointList(j));
  }
  out.erase(std::remove_if(out.begin(), out.end(), [](const auto& c) { return c.size() < 2; }), out.end());
  return out;
}

struct Bounds {
  double x0 = INFINITY, y0 = INFINITY, x1 = -INFINITY, y1 = -INFINITY;
  void Add(const Point& p) {
    if (!std::isfinite(p[0]) || !std::isfinite(p[1])) return;
    x0 = std::min(x0, p[0]), x1 = std::max(x1, p[0]);
    y0 = std::min(y0, p[1]), y1 = std::max(y1, p[1]);
  }
  void Add(const std::vector<Point>& ps) {
    for (const auto& p : ps) Add(p);
  }
  bool empty() const { return !(x0 <= x1 && y0 <= y1); }
  void Pad(double share) {
    const double d = share * std::max({x1 - x0, y1 - y0, 1e-9});
    x0 -= d, x1 += d, y0 -= d, y1 += d;
  }
};

struct Common {
  std::string unit;  // "m", or "world units"
  std::vector<internal::WktPolygon> polygons;
  std::optional<Point> witness;
  std::optional<double> witness_value;
  std::optional<Point> center_point;  // x_c, c = g(x_c)
  std::optional<Point> preimage;      // g^-1(c) when no centre point
  std::vector<Point> x_prime;         // boundary of X' (coverage), or g^-1 of the ball's boundary
  bool x_prime_from_coverage = false;
  double radius = 0;
  std::string radius_label;  // r as a claim (report_util.h FormatRadius)
  bool certified = false;    // the safety proof holds (gates aside)
  std::optional<Point> center_z;
  // A sphere world (properties.sphere_world): its disks, with figures.sphere_world's
  // ring (index into boundary_image_z) and g^{-1} of the disk's boundary.
  struct Disk {
    Point center{0, 0};
    double radius = 0;
    int ring = -1;
    std::optional<double> ring_max_sampled;
    std::vector<Point> preimage;
  };
  bool sphere = false;
  std::vector<Disk> disks;
  bool IsDiskRing(int ring) const {
    return std::any_of(disks.begin(), disks.end(), [&](const Disk& d) { return d.ring == ring; });
  }
};

// r as a claim, for labels.
std::string RadiusLabel(const Common& m) { return m.radius_label; }

Common Read(const nlohmann::json& c) {
  Common m;
  m.unit = StringAt(c, "world_unit").value_or("world units");
  if (const auto* wkt = FindPath(c, {"safe_set", "wkt"}); wkt && wkt->is_string()) {
    try {
      m.polygons = internal::ParseWkt(wkt->get<std::string>());
    } catch (const std::exception&) {
      m.polygons.clear();  // the HTML report names the parse error
    }
  }
  if (const auto* w = FindPath(c, {"properties", "boundary_clearance", "witness"})) {
    m.witness = PointOf(Find(*w, "x_world"));
    m.witness_value = NumberAt(*w, "value");
  }
  m.center_point = PointOf(Find(c, "center_point"));
  m.preimage = PointOf(FindPath(c, {"properties", "center_preimage", "preimage_world"}));
  auto curves = CurveList(FindPath(c, {"figures", "x_prime_boundary_world"}));
  m.x_prime_from_coverage = !curves.empty();
  if (curves.empty()) curves = CurveList(FindPath(c, {"figures", "ball_preimage_world"}));
  if (!curves.empty()) m.x_prime = curves[0];
  m.radius = NumberAt(c, "radius").value_or(0);
  m.radius_label = internal::FormatRadius(c, m.radius, 5);
  m.certified = StringAt(c, "safety_verdict").value_or(StringAt(c, "verdict").value_or("")) == "certified";
  m.center_z = PointOf(Find(c, "center"));
  if (const auto* sw = FindPath(c, {"properties", "sphere_world", "disks"}); sw && sw->is_array() && !sw->empty()) {
    m.sphere = true;
    for (const auto& d : *sw) {
      Common::Disk disk;
      const auto at = PointOf(Find(d, "center"));
      const auto rho = NumberAt(d, "radius");
      if (at) disk.center = *at;
      disk.radius = at && rho ? *rho : 0;  // not drawn without both
      m.disks.push_back(disk);
    }
    if (const auto* fd = FindPath(c, {"figures", "sphere_world", "disks"}); fd && fd->is_array())
      for (const auto& d : *fd) {
        const auto i = NumberAt(d, "disk");
        if (!i || !(*i >= 0 && *i < static_cast<double>(m.disks.size()))) continue;
        Common::Disk& disk = m.disks[static_cast<std::size_t>(*i)];
        if (const auto ring = NumberAt(d, "ring")) disk.ring = static_cast<int>(*ring);
        disk.ring_max_sampled = NumberAt(d, "ring_max_sampled");
        disk.preimage = PointList(Find(d, "preimage_world"));
      }
  }
  return m;
}

std::string Unit(const Common& m) { return "(" + m.unit + ")"; }

void DrawSafeSet(svg::Plot& plot, const Common& m, bool filled) {
  for (const auto& poly : m.polygons) {
    std::vector<std::vector<Point>> rings;
    for (const auto& r : poly.rings) rings.push_back(std::vector<Point>(r.begin(), r.end()));
    plot.Rings(rings, filled ? Fill(kSafeFill, 1.0, kInk, 1.6) : Stroke(kInk, 1.6), "safe-set");
  }
}

std::vector<Point> Closed(std::vector<Point> c) {
  if (c.size() > 2 && c.front() != c.back()) c.push_back(c.front());
  return c;
}

void DrawCenter(svg::Plot& plot, const Common& m, bool legend) {
  const std::optional<Point> at = m.center_point ? m.center_point : m.preimage;
  if (!at) return;
  const Style s = Fill(kGold, 1.0, "#6c4400", 1.0);
  plot.Marker(*at, Shape::kStar, 18, s, "centre");
  if (legend) plot.LegendMarker(m.center_point ? "training goal x_c, c = g(x_c)" : "g^-1(c)", Shape::kStar, s);
}

void DrawWitness(svg::Plot& plot, const Common& m, bool legend, bool label_below = false) {
  if (!m.witness) return;
  const Style s = Stroke(kRed, 3);
  plot.Marker(*m.witness, Shape::kCross, 13, s, "witness");
  std::string label = "witness";
  // Its distance bounds the boundary's minimum distance r* from above.
  if (m.witness_value) label += ": r* <= " + internal::FormatUpper(*m.witness_value, 5);
  plot.Label(*m.witness, label, kRed, label_below);
  if (legend) plot.LegendMarker("witness: the boundary point closest to the ball", Shape::kCross, s);
}

// ------------------------------------------------------------------ world

std::optional<Figure> WorldFigure(const nlohmann::json& c, const Common& m, const std::string& id) {
  const nlohmann::json* trajectories = FindPath(c, {"figures", "trajectories"});
  Bounds b;
  for (const auto& poly : m.polygons)
    for (const auto& r : poly.rings) b.Add(std::vector<Point>(r.begin(), r.end()));
  const Bounds safe_bounds = b;
  b.Add(m.x_prime);
  if (m.witness) b.Add(*m.witness);
  if (m.center_point) b.Add(*m.center_point);
  if (b.empty()) return std::nullopt;
  // Trajectories may leave the frame (a goal outside X'): the safe set and X' decide it.
  if (!safe_bounds.empty()) {
    const double span = std::max(safe_bounds.x1 - safe_bounds.x0, safe_bounds.y1 - safe_bounds.y0);
    b.x0 = std::max(b.x0, safe_bounds.x0 - span), b.x1 = std::min(b.x1, safe_bounds.x1 + span);
    b.y0 = std::max(b.y0, safe_bounds.y0 - span), b.y1 = std::min(b.y1, safe_bounds.y1 + span);
  }
  b.Pad(0.04);
  svg::PlotOptions o;
  o.title = m.sphere      ? (m.certified ? "World space: the certified set X' = g^-1(Z) inside the safe set"
                                         : "World space: the safe set and g^-1(Z), not certified")
            : m.certified ? "World space: the certified set X' inside the safe set"
                          : "World space: the safe set and g^-1(B(c, r)), not certified";
  o.equal_aspect = true;
  o.id = id + "-world";
  svg::Plot plot({"x " + Unit(m), b.x0, b.x1}, {"y " + Unit(m), b.y0, b.y1}, o);
  DrawSafeSet(plot, m, true);
  if (!m.polygons.empty()) plot.LegendPatch("safe set X_safe", Fill(kSafeFill, 1.0, kInk, 1.6));
  if (m.sphere && m.x_prime.size() > 2) {
    // X' = g^{-1}(B) minus the disks' preimages: one path, the holes left open.
    std::vector<std::vector<Point>> rings = {m.x_prime};
    int holes = 0;
    for (const auto& d : m.disks)
      if (d.preimage.size() > 2) rings.push_back(d.preimage), ++holes;
    plot.Rings(rings, Fill(kBlue, 0.16, kBlue, 1.8), "x-prime");
    plot.LegendPatch(m.certified ? "X' = g^-1(Z) = g^-1(B(c, R)) minus the g^-1(D_i)" : "g^-1(Z) (not certified)",
                     Fill(kBlue, 0.16, kBlue, 1.8));
    for (std::size_t i = 0; i < m.disks.size(); ++i) {
      const auto& pre = m.disks[i].preimage;
      if (pre.size() < 3) continue;
      plot.Polyline(Closed(pre), Stroke(kGreen, 1.6, "4 2"), "disk-preimage");
      // The label right of the curve, where it does not hide the obstacle.
      const Point right =
          *std::max_element(pre.begin(), pre.end(), [](const Point& a, const Point& b) { return a[0] < b[0]; });
      plot.Label(right, "g^-1(D" + std::to_string(i + 1) + ")", kGreen);
    }
    if (holes) plot.LegendLine("g^-1(boundary of D_i): a hole of X' around an obstacle", Stroke(kGreen, 1.6, "4 2"));
  } else if (m.x_prime.size() > 2) {
    plot.Rings({m.x_prime}, Fill(kBlue, 0.16, kBlue, 1.8), "x-prime");
    plot.LegendPatch(m.x_prime_from_coverage ? "X' = g^-1(B(c, r))" : "g^-1(B(c, r)) (not certified)",
                     Fill(kBlue, 0.16, kBlue, 1.8));
  }
  int training = 0, unseen = 0;
  std::optional<Point> unseen_goal;
  bool unseen_outside = false;
  if (trajectories && trajectories->is_array()) {
    for (const auto& t : *trajectories) {
      const std::vector<Point> x = PointList(Find(t, "x_world"));
      if (x.size() < 2) continue;
      const bool is_training = StringAt(t, "goal").value_or("") != "unseen goal";
      const Style s = Stroke(is_training ? kTrainingPath : kUnseenPath, 1.7, is_training ? "" : "5 3");
      plot.Polyline(x, s, is_training ? "trajectory training" : "trajectory unseen");
      plot.Marker(x.front(), Shape::kCircle, 7, Fill("#ffffff", 1.0, s.stroke, 1.5), "start");
      (is_training ? training : unseen)++;
      if (!is_training) {
        unseen_goal = PointOf(Find(t, "goal_world"));
        const auto* inside = Find(t, "goal_inside_ball");
        unseen_outside = inside && inside->is_boolean() && !inside->get<bool>();
      }
    }
  }
  if (training) plot.LegendLine("path to the training goal", Stroke(kTrainingPath, 1.7));
  if (unseen)
    plot.LegendLine(unseen_outside ? "path to the unseen goal (outside X')" : "path to the unseen goal",
                    Stroke(kUnseenPath, 1.7, "5 3"));
  if (training || unseen)
    plot.LegendMarker("start on 0.9 x the ball's boundary", Shape::kCircle, Fill("#ffffff", 1.0, kInk, 1.5));
  if (unseen_goal) {
    const Style s = Fill(kPurple, 1.0, "#3e1f79", 1.0);
    plot.Marker(*unseen_goal, Shape::kDiamond, 14, s, "unseen-goal");
    plot.LegendMarker("unseen goal", Shape::kDiamond, s);
  }
  DrawCenter(plot, m, true);
  DrawWitness(plot, m, true);
  Figure f;
  f.name = "world";
  f.file = "figure-world.svg";
  f.title = o.title;
  if (m.sphere)
    f.caption = "World coordinates " + Unit(m) + ". Green: the safe set X_safe (holes white). Blue: " +
                (m.certified ? std::string("X' = g^-1(Z), the set the planner may use")
                             : std::string("g^-1(Z); not certified, so not safe to use")) +
                ", Z the ball B(c, R) minus the disks D_i: its outline is g^-1 of the ball's boundary, its holes "
                "(dashed green) g^-1 of the disks' boundaries, each around an obstacle. Lines: planner "
                "trajectories x(t) = g^-1(z(t)), z(t) the shortest path in Z around the disks, from starts on the "
                "ball to the training goal (solid) and to an unseen goal (dashed). Red cross: the witness.";
  else
    f.caption = "World coordinates " + Unit(m) + ". Green: the safe set X_safe (holes white). Blue: " +
                (m.x_prime_from_coverage ? std::string("X' = g^-1(B(c, r)), the set the planner may use")
                                         : std::string("g^-1(B(c, r)); not certified, so not safe to use")) +
                ". Lines: planner trajectories x(t) = g^-1(z(t)) from starts on the ball to the training goal"
                " (solid) and to an unseen goal (dashed). Red cross: the witness.";
  if (m.x_prime.empty()) f.caption += " The boundary of X' is not in this certificate.";
  f.svg = plot.Render();
  return f;
}

// ------------------------------------------------------------------ z-space

std::optional<Figure> ZFigure(const nlohmann::json& c, const Common& m, const std::string& id) {
  const auto image = CurveList(FindPath(c, {"figures", "boundary_image_z"}));
  if (!m.center_z || (image.empty() && !(m.radius > 0))) return std::nullopt;
  const Point cz = *m.center_z;
  const double r = m.radius;
  Bounds b;
  for (const auto& curve : image) b.Add(curve);
  const nlohmann::json* trajectories = FindPath(c, {"figures", "trajectories"});
  if (trajectories && trajectories->is_array())
    for (const auto& t : *trajectories) b.Add(PointList(Find(t, "z")));
  if (r > 0) b.Add(Point{cz[0] - r, cz[1] - r}), b.Add(Point{cz[0] + r, cz[1] + r});
  b.Add(cz);
  bool clipped = false;
  const double reach = std::max(r, 1e-9) * 4;
  if (r > 0 && (b.x1 - b.x0 > 2 * reach || b.y1 - b.y0 > 2 * reach)) {
    b = Bounds{};
    b.Add(Point{cz[0] - reach, cz[1] - reach});
    b.Add(Point{cz[0] + reach, cz[1] + reach});
    clipped = true;
  }
  b.Pad(0.03);
  svg::PlotOptions o;
  o.title = m.sphere ? "z-space: the sphere world Z = B(c, R) minus the disks D_i, and the rings' images"
                     : "z-space: the ball B(c, r) and the image of the safe set's boundary";
  o.equal_aspect = true;
  o.id = id + "-zspace";
  svg::Plot plot({"z1 (model output)", b.x0, b.x1}, {"z2 (model output)", b.y0, b.y1}, o);
  if (r > 0) {
    plot.Circle(cz, r, Fill(kBlue, 0.16, kBlue, 1.8), "ball");
    plot.LegendPatch((m.sphere ? "ball B(c, R), R = " : "ball B(c, r), r = ") + RadiusLabel(m),
                     Fill(kBlue, 0.16, kBlue, 1.8));
  }
  if (m.sphere) {
    // The disks are cut out of Z (white), each hole's ring image inside its disk.
    int drawn = 0;
    for (std::size_t i = 0; i < m.disks.size(); ++i) {
      const auto& d = m.disks[i];
      if (!(d.radius > 0)) continue;
      plot.Circle(d.center, d.radius, Fill("#ffffff", 1.0, kInk, 1.2), "disk");
      plot.Label({d.center[0] + d.radius, d.center[1]}, "D" + std::to_string(i + 1), kInk);
      ++drawn;
    }
    if (drawn) plot.LegendPatch("disk D_i = B(c_i, rho_i), removed from Z", Fill("#ffffff", 1.0, kInk, 1.2));
    bool exterior = false, inner = false;
    for (std::size_t k = 0; k < image.size(); ++k) {
      const bool disk_ring = m.IsDiskRing(static_cast<int>(k));
      plot.Polyline(image[k], disk_ring ? Stroke(kGreen, 1.6) : Stroke(kInk, 1.4),
                    disk_ring ? "ring-image" : "boundary-image");
      (disk_ring ? inner : exterior) = true;
    }
    const bool holes_without_disk = image.size() > m.polygons.size() + static_cast<std::size_t>(std::count_if(
                                                                           m.disks.begin(), m.disks.end(),
                                                                           [](const auto& d) { return d.ring >= 0; }));
    if (exterior)
      plot.LegendLine(holes_without_disk ? "g(outer ring, holes without a disk): outside the ball"
                                         : "g(outer ring): outside the ball",
                      Stroke(kInk, 1.4));
    if (inner) plot.LegendLine("g(hole ring): inside its disk", Stroke(kGreen, 1.6));
  } else {
    for (const auto& curve : image) plot.Polyline(curve, Stroke(kInk, 1.4), "boundary-image");
    if (!image.empty()) plot.LegendLine("g(boundary of X_safe)", Stroke(kInk, 1.4));
  }
  int training = 0, unseen = 0;
  if (trajectories && trajectories->is_array()) {
    for (const auto& t : *trajectories) {
      const std::vector<Point> z = PointList(Find(t, "z"));
      if (z.size() < 2) continue;
      const bool is_training = StringAt(t, "goal").value_or("") != "unseen goal";
      const Style s = Stroke(is_training ? kTrainingPath : kUnseenPath, 1.7, is_training ? "" : "5 3");
      plot.Polyline(z, s, is_training ? "trajectory training" : "trajectory unseen");
      plot.Marker(z.front(), Shape::kCircle, 7, Fill("#ffffff", 1.0, s.stroke, 1.5), "start");
      (is_training ? training : unseen)++;
      if (!is_training)
        if (const auto g = PointOf(Find(t, "goal_z")))
          plot.Marker(*g, Shape::kDiamond, 14, Fill(kPurple, 1.0, "#3e1f79", 1.0), "unseen-goal");
    }
  }
  if (training)
    plot.LegendLine(m.sphere ? "z-path to c (training goal)" : "z-line to c (training goal)",
                    Stroke(kTrainingPath, 1.7));
  if (unseen)
    plot.LegendLine(m.sphere ? "z-path to g(unseen goal)" : "z-line to g(unseen goal)",
                    Stroke(kUnseenPath, 1.7, "5 3"));
  plot.Marker(cz, Shape::kStar, 18, Fill(kGold, 1.0, "#6c4400", 1.0), "centre");
  plot.LegendMarker("centre c", Shape::kStar, Fill(kGold, 1.0, "#6c4400", 1.0));
  if (const auto wz = PointOf(FindPath(c, {"figures", "witness_z"}))) {
    plot.Marker(*wz, Shape::kCross, 13, Stroke(kRed, 3), "witness");
    plot.Label(*wz, "g(witness)", kRed);
    plot.LegendMarker("g(witness), closest to c", Shape::kCross, Stroke(kRed, 3));
  }
  Figure f;
  f.name = "zspace";
  f.file = "figure-zspace.svg";
  f.title = o.title;
  if (m.sphere)
    f.caption =
        "z-space (the map's output). Blue: the sphere world Z, the ball B(c, R) with the disks D_i (white) cut "
        "out; black: the image of the outer ring, which must stay outside the ball; green: the image of each "
        "hole's ring, which must stay inside its disk; lines: the planner's shortest paths z(t) in Z around the "
        "disks, from starts on the ball to the goals.";
  else
    f.caption =
        "z-space (the map's output). Blue: the ball B(c, r); black: the image g(boundary of X_safe), which must "
        "stay outside the ball; lines: the planner's straight paths z(t) from starts on the ball to the goals.";
  if (clipped) f.caption += " The view is cut at 4 r around c; the image reaches further.";
  if (image.empty()) f.caption += " The boundary image is not in this certificate.";
  f.svg = plot.Render();
  return f;
}

// ------------------------------------------------------------------ clearance

std::optional<Figure> ClearanceFigure(const nlohmann::json& c, const Common& m, const std::string& id) {
  const nlohmann::json* p = FindPath(c, {"figures", "clearance_profile"});
  if (!p) return std::nullopt;
  const auto* arc = Find(*p, "arc_length");
  const auto* dist = Find(*p, "distance");
  if (!arc || !dist || !arc->is_array() || !dist->is_array() || arc->size() != dist->size() || arc->size() < 2)
    return std::nullopt;
  std::vector<int> starts;
  if (const auto* rs = Find(*p, "ring_start"); rs && rs->is_array())
    for (const auto& v : *rs)
      if (v.is_number_integer()) starts.push_back(v.get<int>());
  if (starts.empty() || starts[0] != 0) starts.insert(starts.begin(), 0);
  std::vector<std::vector<Point>> rings;
  double dmin = INFINITY, dmax = 0, smax = 0;
  // A sphere world's hole rings map inside their disks, not outside the ball:
  // |g(x) - c| says nothing about them (the z-space figure draws them).
  int ring = -1;
  std::vector<int> left_out;
  for (std::size_t i = 0; i < arc->size(); ++i) {
    if (!(*arc)[i].is_number() || !(*dist)[i].is_number()) continue;
    const bool begins = std::find(starts.begin(), starts.end(), static_cast<int>(i)) != starts.end();
    if (begins || ring < 0) ++ring;
    const double s = (*arc)[i].get<double>(), d = (*dist)[i].get<double>();
    if (m.sphere && m.IsDiskRing(ring)) {
      if (left_out.empty() || left_out.back() != ring) left_out.push_back(ring);
      continue;
    }
    smax = std::max(smax, s);
    if (rings.empty() || begins) rings.emplace_back();
    rings.back().push_back({s, d});
    dmin = std::min(dmin, d), dmax = std::max(dmax, d);
  }
  if (!(dmax > 0)) return std::nullopt;
  const double r = m.radius;
  // Keep r and the minimum readable when far-away boundary points map very far.
  double ytop = dmax;
  bool cut = false;
  const double scale = std::max(r, dmin);
  if (scale > 0 && dmax > 6 * scale) {
    ytop = 6 * scale;
    cut = true;
  }
  svg::PlotOptions o;
  o.title = m.sphere ? "Clearance |g(x) - c| along the rings assigned to the exterior of the ball"
                     : "Clearance |g(x) - c| along the safe set's boundary";
  o.id = id + "-clearance";
  o.plot_height = 300;
  svg::Plot plot({"arc length along the boundary " + Unit(m), 0, smax}, {"|g(x) - c| (z-space)", 0, ytop * 1.05}, o);
  if (r > 0) {
    plot.Cell(0, 0, smax, r, "#ffebe9", "inside-ball");
    plot.LegendPatch("below r: inside the ball (forbidden)", Fill("#ffebe9", 1.0, "#ffcecb", 1.0));
  }
  for (std::size_t k = 1; k < starts.size(); ++k)
    if (starts[k] < static_cast<int>(arc->size()) && (*arc)[starts[k]].is_number() &&
        !(m.sphere && m.IsDiskRing(static_cast<int>(k))))
      plot.VerticalLine((*arc)[starts[k]].get<double>(), Stroke("#8c959f", 1, "3 3"), "ring " + std::to_string(k + 1),
                        "ring-start");
  for (const auto& ring : rings) plot.Polyline(ring, Stroke(kBlue, 1.6), "clearance");
  plot.LegendLine("|g(x) - c| at boundary points", Stroke(kBlue, 1.6));
  if (r > 0) {
    plot.HorizontalLine(r, Stroke(kRed, 1.6, "6 3"), "r = " + RadiusLabel(m), "radius");
    plot.LegendLine("radius r", Stroke(kRed, 1.6, "6 3"));
  }
  if (const auto* w = Find(*p, "witness")) {
    const auto s = NumberAt(*w, "arc_length"), d = NumberAt(*w, "distance");
    if (s && d) {
      plot.Marker({*s, *d}, Shape::kCross, 13, Stroke(kRed, 3), "witness");
      // Below the curve: the band under r is empty on a certified run.
      plot.Label({*s, *d},
                 "witness: r* <= " + internal::FormatUpper(*d, 5) + " at s = " + FormatReadable(*s, 4) + " " + m.unit,
                 kRed, true);
      plot.LegendMarker("witness (minimum)", Shape::kCross, Stroke(kRed, 3));
    }
  }
  Figure f;
  f.name = "clearance";
  f.file = "figure-clearance.svg";
  f.title = o.title;
  f.caption = "Distance of g(x) from the centre c for x along every ring of the boundary (arc length " + Unit(m) +
              "; dashed grey lines: a new ring starts). The safety proof needs the curve above r everywhere; the "
              "witness is its minimum, sampled here and proved in the properties.";
  if (cut) f.caption += " The vertical axis is cut at 6x max(r, minimum).";
  if (!left_out.empty()) {
    std::string list;
    for (std::size_t k = 0; k < left_out.size(); ++k)
      list += (k == 0 ? "" : k + 1 == left_out.size() ? " and " : ", ") + std::to_string(left_out[k] + 1);
    f.caption += std::string(" Ring") + (left_out.size() > 1 ? "s " : " ") + list +
                 " (holes with a disk of the sphere world) are left out: their images must stay inside their disks, "
                 "not outside the ball (z-space figure).";
  }
  f.svg = plot.Render();
  return f;
}

// ------------------------------------------------------------------ leak

std::optional<Figure> LeakFigure(const nlohmann::json& c, const Common& m, const std::string& id) {
  const nlohmann::json* leak = FindPath(c, {"figures", "leak"});
  if (!leak) return std::nullopt;
  const auto x0 = NumberAt(*leak, "x0"), y0 = NumberAt(*leak, "y0"), dx = NumberAt(*leak, "dx"),
             dy = NumberAt(*leak, "dy");
  const auto nx = NumberAt(*leak, "nx"), ny = NumberAt(*leak, "ny");
  if (!x0 || !y0 || !dx || !dy || !nx || !ny || !(*dx > 0) || !(*dy > 0)) return std::nullopt;
  const std::vector<Point> ball = PointList(Find(*leak, "ball_preimage_world"));
  // The view: where the leak is (figure data may zoom in on a sliver), else everything.
  Bounds b;
  const std::vector<Point> view = PointList(Find(*leak, "view_world"));
  const auto* zoomed_flag = Find(*leak, "zoomed");
  const bool zoomed = view.size() == 2 && zoomed_flag && zoomed_flag->is_boolean() && zoomed_flag->get<bool>();
  if (zoomed) {
    b.Add(view);
  } else {
    for (const auto& poly : m.polygons)
      for (const auto& r : poly.rings) b.Add(std::vector<Point>(r.begin(), r.end()));
    b.Add(ball);
    b.Add(Point{*x0, *y0});
    b.Add(Point{*x0 + *nx * *dx, *y0 + *ny * *dy});
    b.Pad(0.02);
  }
  svg::PlotOptions o;
  o.title = zoomed ? "Violation: where g^-1(B(c, r)) leaks out of the safe set (zoomed)"
                   : "Violation: where g^-1(B(c, r)) leaks out of the safe set";
  o.equal_aspect = true;
  o.id = id + "-leak";
  svg::Plot plot({"x " + Unit(m), b.x0, b.x1}, {"y " + Unit(m), b.y0, b.y1}, o);
  DrawSafeSet(plot, m, true);
  if (!m.polygons.empty()) plot.LegendPatch("safe set X_safe", Fill(kSafeFill, 1.0, kInk, 1.6));
  // The boundary inside the ball first, the leak cells over it (at least 4 px: a
  // leak is often a thin band along a wall), the ball's preimage dashed on top.
  bool any_inside = false;
  for (const auto& run : CurveList(Find(*leak, "boundary_inside_ball_world"))) {
    plot.Polyline(run, Stroke("#82071e", 2.5), "boundary-inside-ball");
    any_inside = true;
  }
  if (any_inside) plot.LegendLine("boundary points inside the ball", Stroke("#82071e", 2.5));
  int cells = 0;
  if (const auto* list = Find(*leak, "cells"); list && list->is_array()) {
    for (const auto& cell : *list) {
      if (!cell.is_array() || cell.size() != 2 || !cell[0].is_number() || !cell[1].is_number()) continue;
      const double i = cell[0].get<double>(), j = cell[1].get<double>();
      plot.Cell(*x0 + i * *dx, *y0 + j * *dy, *x0 + (i + 1) * *dx, *y0 + (j + 1) * *dy, "#ff8182", "leak-cell", 4);
      ++cells;
    }
  }
  if (cells) plot.LegendPatch("g^-1(B) outside X_safe (the leak)", Fill("#ff8182"));
  if (ball.size() > 2) {
    // Open polyline: near a zoomed view only a stretch of the curve is stored.
    plot.Polyline(zoomed ? ball : Closed(ball), Stroke(kRed, 1.5, "6 3"), "ball-preimage");
    plot.LegendLine("boundary of g^-1(B(c, r))", Stroke(kRed, 1.5, "6 3"));
  }
  bool any_outside = false;
  if (const auto* runs = Find(*leak, "ball_preimage_outside_world"); runs && runs->is_array()) {
    for (const auto& run : *runs) {
      const std::vector<Point> pts = PointList(&run);
      if (pts.size() >= 2)
        plot.Polyline(pts, Stroke(kRed, 3.5), "ball-preimage-outside");
      else if (pts.size() == 1)
        plot.Marker(pts[0], Shape::kCircle, 5, Fill(kRed), "ball-preimage-outside");
      any_outside = any_outside || !pts.empty();
    }
  }
  if (any_outside) plot.LegendLine("... where it runs outside X_safe", Stroke(kRed, 3.5));
  // The witness's label goes on the side away from the leak, which it would hide.
  bool witness_label_below = false;
  if (const auto deep = PointOf(Find(*leak, "deepest_world"))) {
    const auto depth = NumberAt(*leak, "depth");
    if (depth && *depth > 0)
      plot.Label(*deep, "deepest: <= " + internal::FormatUpper(*depth, 2) + " " + m.unit + " outside", kRed);
    witness_label_below = m.witness && (*deep)[1] > (*m.witness)[1];
  }
  DrawCenter(plot, m, true);
  DrawWitness(plot, m, true, witness_label_below);
  Figure f;
  f.name = "leak";
  f.file = "figure-leak.svg";
  f.title = o.title;
  f.caption = std::string("The requested ball is not safe") + (zoomed ? " (the view zooms in on the leak)" : "") +
              ": the pink cells are points of g^-1(B(c, r)) outside the safe set (a " + FormatReadable(*dx, 3) + " " +
              m.unit + " raster";
  if (const auto a = NumberAt(*leak, "area_estimate"))
    f.caption += ", about " + FormatReadable(*a, 3) + " " + m.unit + "^2";
  f.caption += "); dashed red: the boundary of g^-1(B(c, r)), solid where it runs outside the safe set";
  if (const auto depth = NumberAt(*leak, "depth"); depth && *depth > 0)
    f.caption += " (at most " + internal::FormatUpper(*depth, 2) + " " + m.unit + " outside)";
  f.caption +=
      "; dark red: stretches of the safe set's boundary that g maps inside the ball. A radius below the "
      "witness's distance removes them.";
  f.svg = plot.Render();
  return f;
}

// ------------------------------------------------------------------ sigma_min raster

std::optional<Figure> SigmaFigure(const nlohmann::json& c, const Common& m, const std::string& id) {
  const nlohmann::json* s = FindPath(c, {"figures", "sigma_min_raster"});
  if (!s) return std::nullopt;
  const auto x0 = NumberAt(*s, "x0"), y0 = NumberAt(*s, "y0"), dx = NumberAt(*s, "dx"), dy = NumberAt(*s, "dy");
  const auto nxd = NumberAt(*s, "nx"), nyd = NumberAt(*s, "ny");
  const auto* values = Find(*s, "log10_values");
  if (!x0 || !y0 || !dx || !dy || !nxd || !nyd || !values || !values->is_array()) return std::nullopt;
  const long nx = std::lround(*nxd), ny = std::lround(*nyd);
  if (nx <= 0 || ny <= 0 || static_cast<long>(values->size()) != nx * ny || !(*dx > 0) || !(*dy > 0))
    return std::nullopt;
  double lo = INFINITY, hi = -INFINITY;
  for (const auto& v : *values)
    if (v.is_number() && std::isfinite(v.get<double>()))
      lo = std::min(lo, v.get<double>()), hi = std::max(hi, v.get<double>());
  if (!(lo <= hi)) return std::nullopt;
  // The bar starts at or below the certified minimum (the cells' bounds are
  // each above it; log10 may round up by an ulp, hence the step down).
  const auto certified_min = NumberAt(*FindPathOr(c, {"properties", "lipschitz", "sigma_min"}), "lower_bound");
  const bool bar_from_certified = certified_min && *certified_min > 0 && std::isfinite(std::log10(*certified_min));
  const double certified_at =
      bar_from_certified ? std::nextafter(std::nextafter(std::log10(*certified_min), -INFINITY), -INFINITY) : lo;
  lo = std::min(lo, certified_at);
  if (hi - lo < 1e-9) hi = lo + 1;
  Bounds b;
  for (const auto& poly : m.polygons)
    for (const auto& r : poly.rings) b.Add(std::vector<Point>(r.begin(), r.end()));
  b.Add(Point{*x0, *y0});
  b.Add(Point{*x0 + nx * *dx, *y0 + ny * *dy});
  b.Pad(0.02);
  svg::PlotOptions o;
  o.title = "Certified sigma_min(G(x)) over X'";
  o.equal_aspect = true;
  o.right_margin = 96;  // the colour bar
  o.id = id + "-sigma-min";
  svg::Plot plot({"x " + Unit(m), b.x0, b.x1}, {"y " + Unit(m), b.y0, b.y1}, o);
  for (long j = 0; j < ny; ++j)
    for (long i = 0; i < nx; ++i) {
      const auto& v = (*values)[static_cast<std::size_t>(j * nx + i)];
      if (!v.is_number() || !std::isfinite(v.get<double>())) continue;
      plot.Cell(*x0 + i * *dx, *y0 + j * *dy, *x0 + (i + 1) * *dx, *y0 + (j + 1) * *dy,
                svg::SequentialColor((v.get<double>() - lo) / (hi - lo)), "sigma-cell");
    }
  DrawSafeSet(plot, m, false);
  if (!m.polygons.empty()) plot.LegendLine("boundary of X_safe", Stroke(kInk, 1.6));
  if (m.x_prime.size() > 2) {
    plot.Rings({m.x_prime}, Stroke("#ffffff", 1.6, "4 2"), "x-prime");
    plot.LegendLine("boundary of X'", Stroke("#57606a", 1.6, "4 2"));
  }
  for (const char* which : {"sigma_min", "sigma_max"}) {
    const auto* w = FindPath(c, {"properties", "lipschitz", which, "witness"});
    if (!w) continue;
    const auto at = PointOf(Find(*w, "x_world"));
    if (!at) continue;
    const bool min = std::string(which) == "sigma_min";
    const Style st = min ? Stroke(kRed, 3) : Fill("#ffffff", 1.0, kInk, 1.5);
    plot.Marker(*at, min ? Shape::kCross : Shape::kTriangle, 13, st, min ? "witness sigma-min" : "witness sigma-max");
    std::string label = min ? "sigma_min witness" : "sigma_max witness";
    // Attained values: the minimum is at most, the maximum at least, this.
    if (const auto v = NumberAt(*w, "value"))
      label +=
          min ? ": sigma_min <= " + internal::FormatUpper(*v, 3) : ": sigma_max >= " + internal::FormatLower(*v, 3);
    plot.Label(*at, label, min ? kRed : kInk, /*below=*/!min);
    plot.LegendMarker(min ? "where sigma_min is attained" : "where sigma_max is attained",
                      min ? Shape::kCross : Shape::kTriangle, st);
  }
  std::vector<std::string> stops;
  for (int k = 0; k <= 8; ++k) stops.push_back(svg::SequentialColor(k / 8.0));
  std::vector<std::pair<double, std::string>> ticks;
  // The bottom tick names the certified minimum, rounded down.
  if (bar_from_certified) ticks.emplace_back(certified_at, ">= " + internal::FormatLower(*certified_min, 3));
  for (double t : svg::Plot::NiceTicks(lo, hi, 5)) {
    if (bar_from_certified && std::fabs(t - certified_at) < 0.06 * (hi - lo)) continue;  // would overprint it
    ticks.emplace_back(t, FormatReadable(std::pow(10.0, t), 3));  // a position on the scale, not a bound
  }
  plot.ColorBar(stops, lo, hi, ticks, "sigma_min(G), log scale");
  Figure f;
  f.name = "sigma-min";
  f.file = "figure-sigma-min.svg";
  f.title = o.title;
  f.caption =
      "Each cell of X' coloured by the certified lower bound of the smallest singular value of the Jacobian G "
      "(log scale): dark cells are where g contracts most, so where the planner moves fastest "
      "(|xdot| <= lambda |z* - z| / sigma_min).";
  f.svg = plot.Render();
  return f;
}

}  // namespace

std::vector<Figure> RenderFigures(const nlohmann::json& c, const std::string& id_prefix) {
  std::vector<Figure> out;
  if (!c.is_object()) return out;
  const Common m = Read(c);
  for (auto make : {WorldFigure, ZFigure, ClearanceFigure, LeakFigure, SigmaFigure}) {
    try {
      if (auto f = make(c, m, id_prefix)) out.push_back(std::move(*f));
    } catch (const std::exception&) {
      // Malformed figure data: that figure is left out (documented above).
    }
  }
  return out;
}

const std::vector<std::string>& AllFigureFiles() {
  static const std::vector<std::string> files = {"figure-world.svg", "figure-zspace.svg", "figure-clearance.svg",
                                                 "figure-leak.svg", "figure-sigma-min.svg"};
  return files;
}

std::string StandaloneSvg(const Figure& f) {
  return "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<!-- diffeocert: " + internal::EscapeXml(f.title) + " -->\n" +
         f.svg + "\n";
}

}  // namespace diffeocert::reports
