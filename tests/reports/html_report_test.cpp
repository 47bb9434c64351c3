// The HTML report: the banner in plain words, key numbers rounded with exact
// tooltips, a properties table without broken tokens, the certified constants,
// inline figures, next-step hints, escaping, generic properties.
#include <diffeocert/reports/html_report.h>

#include <gtest/gtest.h>

#include <regex>

#include "tests/reports/report_test_support.h"
#include <diffeocert/reports/report_util.h>
#include <diffeocert/src/error.h>

namespace diffeocert::reports {
namespace {

using testing::Attributes;
using testing::CertifiedCertificate;
using testing::Count;
using testing::kCorridorWkt;
using testing::kSquareWithHoleWkt;
using testing::ViolatedCertificate;
using testing::WellFormed;
using testing::WithFigureData;
using testing::WithLeak;
using testing::WithPlannedConstants;

// The text of every result cell of the properties table.
std::vector<std::string> ResultCells(const std::string& page) {
  const std::size_t at = page.find("<table class=\"properties\"");
  const std::string html = page.substr(at, page.find("</table>", at) - at);
  std::vector<std::string> out;
  const std::regex cell("<td class=\"result\"><span class=\"num\"[^>]*>([^<]*)</span>");
  for (auto it = std::sregex_iterator(html.begin(), html.end(), cell); it != std::sregex_iterator(); ++it)
    out.push_back((*it)[1]);
  return out;
}

TEST(HtmlReportTest, CertifiedBannerInPlainWords) {
  nlohmann::json c = WithFigureData(CertifiedCertificate());
  c["properties"]["coverage"] = {{"status", "measured"},
                                 {"statement", "area(X') / area(X_safe)"},
                                 {"value", 0.9815840123},
                                 {"area_x_prime", 157.0534},
                                 {"area_safe_set", 160.0}};
  const std::string html = RenderHtml(c);
  EXPECT_TRUE(WellFormed(html, /*html=*/true));
  EXPECT_EQ(html.rfind("<!DOCTYPE html>", 0), 0u);
  EXPECT_NE(html.find("<title>diffeocert: CERTIFIED - tv_uneven.safetensors</title>"), std::string::npos);
  EXPECT_NE(html.find("Safety certificate for <span class=\"model\">tv_uneven.safetensors</span>"), std::string::npos);
  EXPECT_NE(html.find("class=\"banner verdict-certified\""), std::string::npos);
  EXPECT_NE(html.find(">CERTIFIED<"), std::string::npos);
  // What was proved, in words, with the radius rounded for reading: down, as
  // a lower bound (0.5175166... is not at least 0.51752).
  EXPECT_NE(html.find("Proved safe: every point of the safe set&#39;s boundary maps at distance at least 0.51751 "
                      "from the centre c"),
            std::string::npos);
  EXPECT_NE(html.find("with r = 0.51751 (the largest provable radius)"), std::string::npos);
  // Key numbers: radius and coverage in percent, exact values in the tooltip.
  EXPECT_NE(html.find("title=\"radius = 0.5175166364225193\">0.51751 (z-space)</span>"), std::string::npos);
  EXPECT_NE(html.find("title=\"coverage.value = 0.9815840123\">98.16% of the safe set (157.05 of 160 m^2)</span>"),
            std::string::npos);
  EXPECT_EQ(html.find("id=\"next-step\""), std::string::npos);  // nothing to do next
  // Inputs keep every digit.
  EXPECT_NE(html.find("63b56638cdf4267a3eed262ca881564648afe1186316a3c80ab77ac633f1ac47"), std::string::npos);
  EXPECT_NE(html.find("01d5cb39b263a8fab59e91a7139cb7df258a25abd167f6186f78e1ce50e01cdc"), std::string::npos);
  EXPECT_NE(html.find("scenario:corridor"), std::string::npos);
  EXPECT_NE(html.find("logmu-logtau"), std::string::npos);
  // Self-contained: no scripts, no external references.
  EXPECT_EQ(html.find("<script"), std::string::npos);
  EXPECT_EQ(html.find("<link"), std::string::npos);
  EXPECT_EQ(html.find("src="), std::string::npos);
  EXPECT_EQ(html.find("href"), std::string::npos);
  EXPECT_EQ(Count(html, "http"), Count(html, "xmlns=\"http://www.w3.org/2000/svg\""));  // SVG namespace only
}

TEST(HtmlReportTest, TableRoundsNumbersAndNeverBreaksTokens) {
  const nlohmann::json c = WithPlannedConstants(WithFigureData(CertifiedCertificate()));
  const std::string html = RenderHtml(c);
  EXPECT_TRUE(WellFormed(html, true));
  // No CSS that breaks words or numbers anywhere.
  EXPECT_EQ(html.find("break-all"), std::string::npos);
  EXPECT_EQ(html.find("overflow-wrap:anywhere;background:#f6f8fa"), html.find("overflow-wrap:anywhere"));  // only <pre>
  EXPECT_NE(html.find("th,td{border:1px solid #d0d7de;padding:.3rem .5rem;text-align:left;vertical-align:top;"
                      "word-break:normal;overflow-wrap:normal;hyphens:none}"),
            std::string::npos);
  EXPECT_NE(html.find("td.name,td.status-cell,td.time{white-space:nowrap}"), std::string::npos);
  // One row per property; results rounded to at most 5 significant digits...
  EXPECT_EQ(Count(html, "<tr class=\"property\""), 6);
  const auto cells = ResultCells(html);
  ASSERT_EQ(cells.size(), 6u);
  const std::regex long_number("[0-9]\\.?[0-9]{6,}");
  for (const auto& cell : cells) EXPECT_FALSE(std::regex_search(cell, long_number)) << cell;
  // ... with the exact values in the cell's tooltip and in the details.
  // Bounds outward: a lower bound down, an upper bound up (and their tooltips on the same sides).
  EXPECT_NE(html.find("title=\"boundary_clearance.lower_bound = 0.5175166364225193; boundary_clearance.upper_bound = "
                      "0.5175166364787085\">r* in [0.51751, 0.51752] (relative gap 1.1e-10)"),
            std::string::npos);
  EXPECT_NE(html.find("sigma_min in [0.00127, 0.00131]; sigma_max &lt;= 369 (attained 360); 48211 linear regions of g "
                      "over conv(X_safe)"),
            std::string::npos);
  EXPECT_NE(html.find("|xdot| &lt;= 27410 m/s, attained 26400; paper&#39;s bound 1.52e+06 at lambda = 1"),
            std::string::npos);
  EXPECT_NE(html.find("kappa in [2.71234e+05, 2.89655e+05]; structural &lt;= 3.16e+08"), std::string::npos);
  EXPECT_NE(html.find(">0.0012712345678<"), std::string::npos);  // details: every digit
}

TEST(HtmlReportTest, CertifiedConstantsWithUnitsInTheBannerAndASection) {
  const std::string html = RenderHtml(WithPlannedConstants(WithFigureData(CertifiedCertificate())));
  // Banner: the certified velocity and kappa with units.
  EXPECT_NE(html.find("<span class=\"label\">planner speed |xdot|</span><span class=\"value\" "
                      "title=\"velocity.upper_bound_world = 27409.580246913\">&lt;= 27410 m/s at lambda = 1</span>"
                      "<span class=\"note\">certified</span>"),
            std::string::npos);
  EXPECT_NE(html.find("<span class=\"label\">overshoot constant kappa</span><span class=\"value\" "
                      "title=\"stability.kappa.upper_bound = 289654.25\">&lt;= 2.897e+05</span>"),
            std::string::npos);
  EXPECT_NE(html.find("<span class=\"label\">sigma_min(G) on X&#39;</span><span class=\"value\" "
                      "title=\"lipschitz.sigma_min.lower_bound = 0.0012712345677999999\">&gt;= 0.001271</span>"),
            std::string::npos);
  // The constants section shows them, exact, not collapsed.
  const std::size_t section = html.find("<h2 id=\"constants\">Certified constants</h2>");
  ASSERT_NE(section, std::string::npos);
  const std::string body = html.substr(section, html.find("</table>", section) - section);
  EXPECT_EQ(body.find("<details"), std::string::npos);
  // Bounds rounded, exact values beside them (wrapping at spaces only), the witness rounded with its exact tooltip.
  EXPECT_NE(
      body.find("sigma_min(G(x)) over X&#39;</td><td class=\"result\"><span class=\"num\">[0.001271, 0.00131]"
                "</span></td><td><span class=\"val\">lower 0.0012712345677999999, upper 0.0013098765432</span></td>"
                "<td><span class=\"num\" title=\"(-2.05, -0.25)\">(-2.05, -0.25)</span>"),
      std::string::npos);
  EXPECT_NE(
      body.find("planner speed |f(x, x*)|, certified</td><td class=\"result\"><span class=\"num\">&lt;= 27410 m/s"),
      std::string::npos);
  EXPECT_NE(body.find(">&gt;= 26400 m/s</span></td><td><span class=\"val\">26403.2</span></td><td><span class=\"num\" "
                      "title=\"(-2.05, -0.2)\">(-2.05, -0.2)</span>"),
            std::string::npos);
  EXPECT_NE(body.find("overshoot constant kappa</td><td class=\"result\"><span class=\"num\">[2.712e+05, 2.897e+05]"),
            std::string::npos);
  EXPECT_NE(body.find(">1.25e-12<"), std::string::npos);
  EXPECT_NE(body.find("structural nu_g"), std::string::npos);
}

TEST(HtmlReportTest, AbsentConstantsUseTheSampledOnesSaySoAndShowNoSection) {
  nlohmann::json c = WithFigureData(CertifiedCertificate());
  c["properties"]["local_bounds"] = {{"status", "measured"},
                                     {"statement", "S3-S6 sampled"},
                                     {"lambda", 1.0},
                                     {"sigma_min", 0.00128},
                                     {"sigma_max", 368.0},
                                     {"kappa_local", 287500.0},
                                     {"velocity_bound_local_world", 61533.2}};
  const std::string html = RenderHtml(c);
  EXPECT_EQ(html.find("id=\"constants\""), std::string::npos);
  EXPECT_NE(html.find("&lt;= 61600 m/s at lambda = 1</span><span class=\"note\">sampled, not proved</span>"),
            std::string::npos);
  EXPECT_NE(html.find("~ 2.88e+05</span><span class=\"note\">sampled, not proved</span>"), std::string::npos);
}

TEST(HtmlReportTest, FiguresAreInlineSvgWithCaptions) {
  const std::string html = RenderHtml(WithPlannedConstants(WithFigureData(CertifiedCertificate())));
  for (const char* name : {"world", "zspace", "clearance", "sigma-min"})
    EXPECT_EQ(Count(html, std::string("<figure class=\"figure\" id=\"figure-") + name + "\"><svg"), 1) << name;
  EXPECT_EQ(Count(html, "id=\"figure-leak\""), 0);
  EXPECT_EQ(Count(html, "<svg"), 4);
  EXPECT_NE(html.find("<strong>Figure 1.</strong> World coordinates (m)."), std::string::npos);
  EXPECT_NE(html.find("<strong>Figure 4.</strong> Each cell of X&#39;"), std::string::npos);
}

TEST(HtmlReportTest, ViolatedRunExplainsTheWitnessLeakAndNextStep) {
  const nlohmann::json c = WithLeak(WithFigureData(ViolatedCertificate()));
  const std::string html = RenderHtml(c);
  EXPECT_TRUE(WellFormed(html, true));
  EXPECT_NE(html.find("class=\"banner verdict-violated\""), std::string::npos);
  EXPECT_NE(html.find(">VIOLATED<"), std::string::npos);
  EXPECT_NE(
      html.find("Not safe at r = 0.6: the boundary point (-0.5771, 8) m maps at distance 0.51752 &lt;= r from "
                "the centre, so g^-1(B(c, r)) reaches outside the safe set. Radii below 0.51751 are provably safe."),
      std::string::npos);
  EXPECT_NE(html.find("id=\"next-step\"><strong>Next step:</strong> Certify a smaller radius (anything below 0.51751 "
                      "is provably safe; --radius max picks the largest)"),
            std::string::npos);
  EXPECT_EQ(Count(html, "id=\"figure-leak\""), 1);
  EXPECT_NE(html.find("status-violated"), std::string::npos);
}

TEST(HtmlReportTest, InconclusiveBannerAndHint) {
  nlohmann::json c = CertifiedCertificate();
  c["verdict"] = "inconclusive";
  c["radius"] = 0.51751663645;
  c["radius_mode"] = "given";
  c["properties"]["boundary_clearance"]["status"] = "inconclusive";
  const std::string html = RenderHtml(c);
  EXPECT_NE(html.find("class=\"banner verdict-inconclusive\""), std::string::npos);
  EXPECT_NE(html.find(">INCONCLUSIVE<"), std::string::npos);
  EXPECT_NE(html.find("Neither proved nor refuted: r = 0.51752 lies between the proved lower bound 0.51751 and the "
                      "attained upper bound 0.51752"),
            std::string::npos);
  EXPECT_NE(html.find("<strong>Next step:</strong> Not decided within the tolerance or budget: a radius below 0.51751 "
                      "is certifiable"),
            std::string::npos);
}

TEST(HtmlReportTest, GateFailureIsNamedBesideTheSafetyProof) {
  nlohmann::json c = WithFigureData(CertifiedCertificate());
  c["verdict"] = "violated";
  c["safety_verdict"] = "certified";
  c["properties"]["gate_min_coverage"] = {
      {"status", "violated"}, {"statement", "coverage >= 0.99"},
      {"required", 0.99},     {"value", 0.98},
      {"passed", false},      {"detail", "measured coverage 98.00% < required 99.00%"}};
  const std::string html = RenderHtml(c);
  EXPECT_NE(html.find("Proved safe: every point"), std::string::npos);
  EXPECT_NE(html.find("But the property file&#39;s gates do not pass: min_coverage failed (measured coverage 98.00% "
                      "&lt; required 99.00%)."),
            std::string::npos);
  EXPECT_NE(html.find("gate min_coverage</span><span class=\"value\">FAILED: measured coverage 98.00%"),
            std::string::npos);
  EXPECT_NE(html.find("<strong>Next step:</strong> The safety proof holds; a gate does not."), std::string::npos);
}

TEST(HtmlReportTest, SkippedPropertiesAreListed) {
  nlohmann::json c = CertifiedCertificate();
  c["properties"]["coverage"] = {
      {"status", "skipped"}, {"statement", "area(X') / area(X_safe)"}, {"detail", "not requested"}};
  const std::string html = RenderHtml(c);
  EXPECT_NE(html.find("<span class=\"status status-skipped\">skipped</span>"), std::string::npos);
  EXPECT_NE(html.find(">not requested</span>"), std::string::npos);
}

TEST(HtmlReportTest, EscapesFileNamesAndEveryString) {
  nlohmann::json c = CertifiedCertificate();
  c["model"]["path"] = "a<b>&\"c\".safetensors";
  c["safe_set"]["source"] = "<script>alert(1)</script>";
  c["explanation"] = "x < y & z";
  c["properties"]["<img src=x>"] = {{"status", "measured"}, {"statement", "'quoted' \"double\""}};
  const std::string html = RenderHtml(c);
  EXPECT_TRUE(WellFormed(html, true));
  EXPECT_EQ(html.find("a<b>"), std::string::npos);
  EXPECT_EQ(html.find("<script"), std::string::npos);
  EXPECT_EQ(html.find("<img"), std::string::npos);
  EXPECT_NE(html.find("a&lt;b&gt;&amp;&quot;c&quot;.safetensors"), std::string::npos);
  EXPECT_NE(html.find("&lt;script&gt;alert(1)&lt;/script&gt;"), std::string::npos);
  EXPECT_NE(html.find("x &lt; y &amp; z"), std::string::npos);
  EXPECT_NE(html.find("&#39;quoted&#39; &quot;double&quot;"), std::string::npos);
}

TEST(HtmlReportTest, NewPropertiesAppearWithoutCodeChanges) {
  const std::string html = RenderHtml(testing::WithExtraProperties(CertifiedCertificate()));
  EXPECT_TRUE(WellFormed(html, true));
  EXPECT_EQ(Count(html, "<tr class=\"property\""), 4);
  EXPECT_NE(html.find("id=\"property-coverage\""), std::string::npos);
  EXPECT_NE(html.find("status status-measured"), std::string::npos);
  EXPECT_NE(html.find("93.75% of the safe set"), std::string::npos);
  EXPECT_NE(html.find("id=\"property-local_lipschitz\""), std::string::npos);
  EXPECT_NE(html.find("status status-inconclusive"), std::string::npos);
  EXPECT_NE(html.find("[3.25, 4.5]"), std::string::npos);
  EXPECT_NE(html.find("budget exhausted"), std::string::npos);
  EXPECT_NE(html.find("2.50 s"), std::string::npos);
}

TEST(HtmlReportTest, NoGeometryAndBadWktDoNotThrow) {
  nlohmann::json c = CertifiedCertificate();
  c.erase("center_point");
  c.erase("center");
  c["properties"].erase("center_preimage");
  c["properties"]["boundary_clearance"].erase("witness");
  std::string html = RenderHtml(c);
  EXPECT_EQ(Count(html, "<svg"), 0);
  EXPECT_NE(html.find("no figures"), std::string::npos);

  c = WithFigureData(CertifiedCertificate());
  c["safe_set"]["wkt"] = "POLYGON ((0 0, 1 0))";
  html = RenderHtml(c);
  EXPECT_TRUE(WellFormed(html, true));
  EXPECT_NE(html.find("could not be drawn"), std::string::npos);
  EXPECT_EQ(Count(html, "class=\"safe-set\""), 0);
}

TEST(HtmlReportTest, RejectsWhatIsNotACertificate) {
  EXPECT_THROW(RenderHtml(nlohmann::json::array()), Error);
  nlohmann::json c = CertifiedCertificate();
  c["schema"] = "diffeocert.certificate/2";
  EXPECT_THROW(RenderHtml(c), Error);
  c = CertifiedCertificate();
  c["verdict"] = "maybe";
  EXPECT_THROW(RenderHtml(c), Error);
  c = CertifiedCertificate();
  c["properties"]["x"] = 3;
  EXPECT_THROW(RenderHtml(c), Error);
}

TEST(ReportWktTest, PolygonsMultiPolygonsAndErrors) {
  using internal::ParseWkt;
  auto p = ParseWkt(kCorridorWkt);
  ASSERT_EQ(p.size(), 1u);
  ASSERT_EQ(p[0].rings.size(), 1u);
  EXPECT_EQ(p[0].rings[0].size(), 16u);
  EXPECT_EQ(p[0].rings[0][15], (internal::Point{-8, 8}));
  p = ParseWkt(kSquareWithHoleWkt);
  ASSERT_EQ(p[0].rings.size(), 2u);
  EXPECT_EQ(p[0].rings[1].size(), 4u);
  p = ParseWkt(" multipolygon Z (((0 0 1, 1 0 1, 1 1 1, 0 0 1)), ((2 2 0, 3 2 0, 3 3 0)))\n");
  ASSERT_EQ(p.size(), 2u);
  EXPECT_EQ(p[1].rings[0].size(), 3u);  // not closed explicitly: kept as is
  EXPECT_EQ(p[0].rings[0][1], (internal::Point{1, 0}));
  p = ParseWkt("SRID=4326;POLYGON((1e0 -2.5E-1,+3 0,0 3))");
  EXPECT_EQ(p[0].rings[0][0], (internal::Point{1, -0.25}));
  EXPECT_TRUE(ParseWkt("POLYGON EMPTY").empty());
  EXPECT_THROW(ParseWkt("LINESTRING (0 0, 1 1)"), Error);
  EXPECT_THROW(ParseWkt("POLYGON ((0 0, 1 0, 1 1)"), Error);
  EXPECT_THROW(ParseWkt("POLYGON ((0 0, 1 0, x 1))"), Error);
  EXPECT_THROW(ParseWkt("POLYGON ((0 0, 1 0, 1 1)) trailing"), Error);
}

TEST(ReportEscapeTest, InvalidUtf8AndControlCharacters) {
  EXPECT_EQ(internal::EscapeXml("a\x01"
                                "b"),
            "a\xEF\xBF\xBD"
            "b");
  EXPECT_EQ(internal::EscapeXml("\xC3\xA9"), "\xC3\xA9");                                  // é kept
  EXPECT_EQ(internal::EscapeXml("\xC3"), "\xEF\xBF\xBD");                                  // truncated
  EXPECT_EQ(internal::EscapeXml("\xED\xA0\x80"), "\xEF\xBF\xBD\xEF\xBF\xBD\xEF\xBF\xBD");  // surrogate
  EXPECT_EQ(internal::EscapeXml("\t\n"), "\t\n");
}

}  // namespace
}  // namespace diffeocert::reports
