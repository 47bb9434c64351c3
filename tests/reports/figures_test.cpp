// The SVG plotter (ticks, labels, data-to-pixel mapping, legend) and the
// certificate's figures drawn from hand-written figure data.
#include <diffeocert/reports/figures.h>

#include <gtest/gtest.h>

#include <regex>
#include <set>

#include "tests/reports/report_test_support.h"
#include <diffeocert/reports/report_util.h>
#include <diffeocert/reports/svg_plot.h>

namespace diffeocert::reports {
namespace {

using testing::Attributes;
using testing::CertifiedCertificate;
using testing::Count;
using testing::ViolatedCertificate;
using testing::WellFormed;
using testing::WithFigureData;
using testing::WithLeak;
using testing::WithPlannedConstants;

TEST(SvgPlotTest, NiceTicks) {
  EXPECT_EQ(svg::Plot::NiceTicks(0, 1, 5), (std::vector<double>{0, 0.2, 0.4, 0.6000000000000001, 0.8, 1.0}));
  EXPECT_EQ(svg::Plot::NiceTicks(-8, 8, 5), (std::vector<double>{-5, 0, 5}));
  EXPECT_EQ(svg::Plot::NiceTicks(-8.5, 8.5, 8), (std::vector<double>{-7.5, -5, -2.5, 0, 2.5, 5, 7.5}));  // 2.125 -> 2.5
  const auto t = svg::Plot::NiceTicks(0, 20, 4);                                                         // step 5
  EXPECT_EQ(t, (std::vector<double>{0, 5, 10, 15, 20}));
  EXPECT_EQ(svg::Plot::NiceTicks(0, 10, 4).size(), 5u);  // 2.5 steps
  EXPECT_TRUE(svg::Plot::NiceTicks(1, 1, 5).empty());
  EXPECT_TRUE(svg::Plot::NiceTicks(0, INFINITY, 5).empty());
}

TEST(SvgPlotTest, TickLabels) {
  EXPECT_EQ(svg::Plot::TickLabel(-4, 2), "-4");
  EXPECT_EQ(svg::Plot::TickLabel(0.25, 0.25), "0.25");
  EXPECT_EQ(svg::Plot::TickLabel(7.5, 2.5), "7.5");
  EXPECT_EQ(svg::Plot::TickLabel(0.6000000000000001, 0.2), "0.6");
  EXPECT_EQ(svg::Plot::TickLabel(-0.0, 0.5), "0.0");
  EXPECT_EQ(svg::Plot::TickLabel(2e5, 1e5), "2e+05");
}

TEST(SvgPlotTest, DataToPixelsAndEqualAspect) {
  svg::PlotOptions o;
  o.width = 600;
  o.plot_height = 300;
  svg::Plot p({"t (s)", 0, 10}, {"v (m/s)", 0, 5}, o);
  // The plot area spans [left, width - right] x [top, top + height], y upwards.
  EXPECT_DOUBLE_EQ(p.X(0), 72);
  EXPECT_DOUBLE_EQ(p.X(10), 600 - 20);
  EXPECT_DOUBLE_EQ(p.Y(5), 14);
  EXPECT_DOUBLE_EQ(p.Y(0), 14 + 300);
  EXPECT_GT(p.Y(1), p.Y(2));

  o.equal_aspect = true;
  o.title = "map";
  svg::Plot m({"x (m)", -8, 8}, {"y (m)", -2, 2}, o);
  EXPECT_NEAR(std::fabs(m.X(1) - m.X(0)), std::fabs(m.Y(1) - m.Y(0)), 1e-9);
  EXPECT_LE(m.x_axis().lo, -8);
  EXPECT_GE(m.x_axis().hi, 8);
  EXPECT_LE(m.y_axis().lo, -2);
  EXPECT_GE(m.y_axis().hi, 2);
}

TEST(SvgPlotTest, RenderHasAxesTicksLegendAndClipping) {
  svg::PlotOptions o;
  o.title = "speed <profile> & more";
  o.id = "p1";
  svg::Plot p({"time (s)", 0, 4}, {"speed (m/s)", 0, 2}, o);
  svg::Style line;
  line.stroke = "#0969da";
  p.Polyline({{0, 0}, {1, 1}, {2, 1.5}, {4, 2}}, line, "speed");
  p.Polyline({{0, NAN}, {1, 1}}, line, "dropped");  // one finite point: not drawn
  p.Marker({1, 1}, svg::Shape::kCross, 10, line, "mark");
  p.LegendLine("speed", line);
  p.LegendMarker("a point", svg::Shape::kStar, line);
  const std::string s = p.Render();
  EXPECT_TRUE(WellFormed(s));
  EXPECT_EQ(s.rfind("<svg xmlns=\"http://www.w3.org/2000/svg\" id=\"p1\"", 0), 0u);
  EXPECT_NE(s.find("speed &lt;profile&gt; &amp; more"), std::string::npos);
  EXPECT_NE(s.find(">time (s)</text>"), std::string::npos);
  EXPECT_NE(s.find(">speed (m/s)</text>"), std::string::npos);
  EXPECT_GE(Count(s, "class=\"tick-x\""), 3);
  EXPECT_GE(Count(s, "class=\"tick-y\""), 3);
  EXPECT_NE(s.find("<clipPath id=\"p1-clip\">"), std::string::npos);
  EXPECT_NE(s.find("clip-path=\"url(#p1-clip)\""), std::string::npos);
  EXPECT_EQ(Count(s, "class=\"speed\""), 1);
  EXPECT_EQ(Count(s, "class=\"dropped\""), 0);
  EXPECT_EQ(Count(s, "<g class=\"legend\">"), 1);
  EXPECT_NE(s.find(">a point</text>"), std::string::npos);
  // The polyline's first vertex is data (0, 0): the plot area's lower left corner.
  const auto pts = Attributes(s, "polyline", "points");
  ASSERT_EQ(pts.size(), 1u);
  EXPECT_EQ(pts[0].substr(0, pts[0].find(' ')), "72.00,454.00");  // left 72, top 34 + plot height 420
  EXPECT_EQ(s.find("<script"), std::string::npos);
}

TEST(SvgPlotTest, SequentialColors) {
  EXPECT_EQ(svg::SequentialColor(0), "#440154");
  EXPECT_EQ(svg::SequentialColor(1), "#fde725");
  EXPECT_EQ(svg::SequentialColor(-3), "#440154");
  EXPECT_EQ(svg::SequentialColor(NAN), "#440154");
  EXPECT_NE(svg::SequentialColor(0.5), svg::SequentialColor(0.6));
}

TEST(FormatReadableTest, RoundsForReading) {
  using internal::FormatReadable;
  EXPECT_EQ(FormatReadable(2.4583233305480423), "2.458");
  EXPECT_EQ(FormatReadable(2.4583233305480423, 5), "2.4583");
  EXPECT_EQ(FormatReadable(157.05, 5), "157.05");
  EXPECT_EQ(FormatReadable(0.0012712345678, 3), "0.00127");
  EXPECT_EQ(FormatReadable(61533.2, 3), "61500");
  EXPECT_EQ(FormatReadable(27409.580246913), "27410");
  EXPECT_EQ(FormatReadable(2.5), "2.5");
  EXPECT_EQ(FormatReadable(160.0), "160");
  EXPECT_EQ(FormatReadable(3.4e-11, 2), "3.4e-11");
  EXPECT_EQ(FormatReadable(1512641.968, 3), "1.51e+06");
  EXPECT_EQ(FormatReadable(-0.00049), "-4.9e-04");  // below 1e-3: scientific
  EXPECT_EQ(FormatReadable(0.0013), "0.0013");
  EXPECT_EQ(FormatReadable(-0.0), "0");
  EXPECT_EQ(FormatReadable(0.99996, 3), "1");
  EXPECT_EQ(FormatReadable(NAN), "nan");
  EXPECT_EQ(internal::FormatPercent(0.9815840123), "98.16%");
}

std::set<std::string> Names(const std::vector<Figure>& figures) {
  std::set<std::string> out;
  for (const auto& f : figures) out.insert(f.name);
  return out;
}

const Figure& Get(const std::vector<Figure>& figures, const std::string& name) {
  for (const auto& f : figures)
    if (f.name == name) return f;
  throw std::runtime_error("no figure " + name);
}

TEST(FiguresTest, CertifiedRunHasWorldZspaceClearanceAndSigma) {
  const nlohmann::json c = WithPlannedConstants(WithFigureData(CertifiedCertificate()));
  const auto figures = RenderFigures(c, "t");
  EXPECT_EQ(Names(figures), (std::set<std::string>{"world", "zspace", "clearance", "sigma-min"}));
  std::set<std::string> ids;
  for (const auto& f : figures) {
    SCOPED_TRACE(f.name);
    EXPECT_TRUE(WellFormed(f.svg));
    EXPECT_TRUE(WellFormed(StandaloneSvg(f)));
    EXPECT_EQ(StandaloneSvg(f).rfind("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n", 0), 0u);
    EXPECT_EQ(f.file, "figure-" + f.name + ".svg");
    EXPECT_FALSE(f.caption.empty());
    EXPECT_GE(Count(f.svg, "class=\"tick-x\""), 3);
    EXPECT_GE(Count(f.svg, "class=\"tick-y\""), 3);
    EXPECT_EQ(Count(f.svg, "<g class=\"legend\">"), 1);
    EXPECT_EQ(f.svg.find("<script"), std::string::npos);
    EXPECT_EQ(f.svg.find("href"), std::string::npos);  // nothing external
    for (const auto& id : Attributes(f.svg, "svg", "id")) EXPECT_TRUE(ids.insert(id).second) << id;
  }
  const Figure& world = Get(figures, "world");
  EXPECT_NE(world.svg.find(">x (m)</text>"), std::string::npos);
  EXPECT_NE(world.svg.find(">y (m)</text>"), std::string::npos);
  EXPECT_EQ(Count(world.svg, "class=\"safe-set\""), 1);
  EXPECT_EQ(Count(world.svg, "class=\"x-prime\""), 1);
  EXPECT_EQ(Count(world.svg, "class=\"trajectory training\""), 2);
  EXPECT_EQ(Count(world.svg, "class=\"trajectory unseen\""), 1);
  EXPECT_EQ(Count(world.svg, "class=\"witness\""), 1);
  EXPECT_EQ(Count(world.svg, "class=\"centre\""), 1);
  EXPECT_EQ(Count(world.svg, "class=\"unseen-goal\""), 1);
  EXPECT_NE(world.svg.find("witness: r* &lt;= 0.51752"), std::string::npos);  // it bounds r* from above
  EXPECT_NE(world.svg.find(">path to the unseen goal</text>"), std::string::npos);
  // The corridor's 16 vertices in one path, y flipped: (-8, -8) is below (-8, 8).
  const auto d = Attributes(world.svg, "path", "d");
  ASSERT_FALSE(d.empty());
  EXPECT_EQ(Count(d[0], "M") + Count(d[0], "L"), 16);

  const Figure& z = Get(figures, "zspace");
  EXPECT_NE(z.svg.find(">z1 (model output)</text>"), std::string::npos);
  EXPECT_EQ(Count(z.svg, "class=\"ball\""), 1);
  EXPECT_EQ(Count(z.svg, "class=\"boundary-image\""), 1);
  EXPECT_EQ(Count(z.svg, "class=\"trajectory training\""), 2);
  EXPECT_NE(z.svg.find("ball B(c, r), r = 0.51751"), std::string::npos);  // certified at r: shown down
  // The ball is a circle on screen (equal aspect).
  const auto rx = Attributes(z.svg, "ellipse", "rx"), ry = Attributes(z.svg, "ellipse", "ry");
  ASSERT_EQ(rx.size(), 1u);
  EXPECT_NEAR(std::stod(rx[0]), std::stod(ry[0]), 0.02);

  const Figure& cl = Get(figures, "clearance");
  EXPECT_NE(cl.svg.find(">arc length along the boundary (m)</text>"), std::string::npos);
  EXPECT_NE(cl.svg.find(">|g(x) - c| (z-space)</text>"), std::string::npos);
  EXPECT_EQ(Count(cl.svg, "class=\"radius\""), 1);
  EXPECT_NE(cl.svg.find(">r = 0.51751</text>"), std::string::npos);
  EXPECT_EQ(Count(cl.svg, "class=\"witness\""), 1);
  EXPECT_NE(cl.svg.find("witness: r* &lt;= 0.5175 at s = 8"), std::string::npos);

  const Figure& sigma = Get(figures, "sigma-min");
  EXPECT_EQ(Count(sigma.svg, "class=\"sigma-cell\""), 12);  // 16 cells, 4 null
  EXPECT_EQ(Count(sigma.svg, "<g class=\"colorbar\">"), 1);
  EXPECT_NE(sigma.svg.find(">sigma_min(G), log scale</text>"), std::string::npos);
  EXPECT_NE(sigma.svg.find(">0.01</text>"), std::string::npos);  // a colour-bar tick at 10^-2
  EXPECT_EQ(Count(sigma.svg, "class=\"witness sigma-min\""), 1);
  EXPECT_EQ(Count(sigma.svg, "class=\"witness sigma-max\""), 1);
  // The cell at log10 = -2.9 (the minimum) gets the scale's dark end.
  EXPECT_NE(sigma.svg.find("fill=\"#440154\""), std::string::npos);
  EXPECT_NE(sigma.svg.find("fill=\"#fde725\""), std::string::npos);
}

// Issue 28: the colour bar started at the raster's smallest cell, above the certified minimum.
TEST(FiguresTest, SigmaMinColourBarStartsAtTheCertifiedMinimum) {
  nlohmann::json c = WithPlannedConstants(WithFigureData(CertifiedCertificate()));
  c["properties"]["lipschitz"]["sigma_min"]["lower_bound"] = 0.000512;  // log10 -3.29, below the raster's -2.9
  const Figure& sigma = Get(RenderFigures(c), "sigma-min");
  // 0.000512 is 0.000511999...: down to three digits, 5.11e-04.
  EXPECT_NE(sigma.svg.find(">&gt;= 5.11e-04</text>"), std::string::npos) << sigma.svg;
  // The bar's bottom tick sits at its lower end: no tick below it, the minimum's at y = bottom.
  const std::size_t bar = sigma.svg.find("<g class=\"colorbar\">");
  ASSERT_NE(bar, std::string::npos);
  const auto ys = Attributes(sigma.svg.substr(bar, sigma.svg.find("</g>", bar) - bar), "line", "y1");
  ASSERT_FALSE(ys.empty());
  double bottom = 0;
  for (const auto& y : ys) bottom = std::max(bottom, std::stod(y));
  EXPECT_EQ(std::stod(ys[0]), bottom);  // the first tick (the certified minimum) is the lowest on screen
}

TEST(FiguresTest, ViolatedRunDrawsTheLeak) {
  const nlohmann::json c = WithLeak(WithFigureData(ViolatedCertificate()));
  const auto figures = RenderFigures(c);
  ASSERT_TRUE(Names(figures).count("leak"));
  const Figure& leak = Get(figures, "leak");
  EXPECT_TRUE(WellFormed(leak.svg));
  EXPECT_EQ(Count(leak.svg, "class=\"leak-cell\""), 3);
  EXPECT_EQ(Count(leak.svg, "class=\"boundary-inside-ball\""), 1);
  EXPECT_EQ(Count(leak.svg, "class=\"ball-preimage\""), 1);
  EXPECT_NE(leak.caption.find("about 0.75 m^2"), std::string::npos);
  EXPECT_NE(leak.svg.find(">g^-1(B) outside X_safe (the leak)</text>"), std::string::npos);
}

TEST(FiguresTest, AbsentOrMalformedDataLeavesFiguresOut) {
  // No wkt and no figure data: the witness and centre in world space, the ball in z-space, nothing else.
  EXPECT_EQ(Names(RenderFigures(CertifiedCertificate())), (std::set<std::string>{"world", "zspace"}));
  EXPECT_TRUE(RenderFigures(nlohmann::json::array()).empty());
  nlohmann::json c = WithFigureData(CertifiedCertificate());
  c["figures"]["trajectories"] = "garbage";
  c["figures"]["clearance_profile"]["distance"] = {1, 2};  // length mismatch
  c["figures"]["sigma_min_raster"] = {{"nx", 3}};
  c["figures"]["leak"] = {{"dx", -1}};
  const auto figures = RenderFigures(c);
  EXPECT_EQ(Names(figures), (std::set<std::string>{"world", "zspace"}));
  for (const auto& f : figures) EXPECT_TRUE(WellFormed(f.svg));
  c["safe_set"]["wkt"] = "POLYGON ((0 0, 1 0))";  // malformed: the world figure keeps X' and the witness
  EXPECT_TRUE(Names(RenderFigures(c)).count("world"));
}

}  // namespace
}  // namespace diffeocert::reports
