// The HTML report: verdict banner, numbers with full digits, one SVG path per
// ring, witness and centre markers, escaping, generic properties.
#include "reports/html_report.h"

#include <gtest/gtest.h>

#include <regex>

#include "reports/report_util.h"
#include "src/error.h"
#include "tests/reports/report_test_support.h"

namespace diffeocert::reports {
namespace {

using testing::Attributes;
using testing::CertifiedCertificate;
using testing::Count;
using testing::kCorridorWkt;
using testing::kSquareWithHoleWkt;
using testing::ViolatedCertificate;
using testing::WellFormed;

// Vertices of an SVG path "M x y L x y ... Z".
int PathVertices(const std::string& d) { return Count(d, "M") + Count(d, "L"); }

TEST(HtmlReportTest, CertifiedBannerNumbersAndInputs) {
  nlohmann::json c = CertifiedCertificate();
  c["safe_set"]["wkt"] = kCorridorWkt;
  const std::string html = RenderHtml(c);
  EXPECT_TRUE(WellFormed(html, /*html=*/true));
  EXPECT_EQ(html.rfind("<!DOCTYPE html>", 0), 0u);
  EXPECT_NE(html.find("class=\"banner verdict-certified\""), std::string::npos);
  EXPECT_NE(html.find(">CERTIFIED<"), std::string::npos);
  EXPECT_NE(html.find("every boundary point maps at distance &gt;= 0.517517"), std::string::npos);
  // Bounds and radius with every digit (round-trip shortest form).
  EXPECT_NE(html.find("0.5175166364225193"), std::string::npos);
  EXPECT_NE(html.find("0.5175166364787085"), std::string::npos);
  EXPECT_NE(html.find("0.5175166364506141"), std::string::npos);  // witness value
  EXPECT_NE(html.find("lower bound 0.5175166364225193"), std::string::npos);
  EXPECT_NE(html.find("upper bound 0.5175166364787085"), std::string::npos);
  EXPECT_NE(html.find("r = 0.5175166364225193"), std::string::npos);
  // Properties table: one row per property, with status, method, timing.
  EXPECT_EQ(Count(html, "<tr class=\"property\""), 2);
  EXPECT_NE(html.find("id=\"property-boundary_clearance\""), std::string::npos);
  EXPECT_NE(html.find("id=\"property-center_preimage\""), std::string::npos);
  EXPECT_NE(html.find("exact-relu-sweep"), std::string::npos);
  EXPECT_NE(html.find("0.175 s"), std::string::npos);
  EXPECT_NE(html.find("g^{-1}(c) lies in the interior of X_safe"), std::string::npos);
  // Inputs.
  EXPECT_NE(html.find("63b56638cdf4267a3eed262ca881564648afe1186316a3c80ab77ac633f1ac47"), std::string::npos);
  EXPECT_NE(html.find("01d5cb39b263a8fab59e91a7139cb7df258a25abd167f6186f78e1ce50e01cdc"), std::string::npos);
  EXPECT_NE(html.find("../shared/testvectors/tv_uneven.safetensors"), std::string::npos);
  EXPECT_NE(html.find("scenario:corridor"), std::string::npos);
  EXPECT_NE(html.find("logmu-logtau"), std::string::npos);
  EXPECT_NE(html.find(">160.0<"), std::string::npos);
  // Self-contained: no scripts, no external references.
  EXPECT_EQ(html.find("<script"), std::string::npos);
  EXPECT_EQ(html.find("<link"), std::string::npos);
  EXPECT_EQ(html.find("src="), std::string::npos);
  EXPECT_EQ(Count(html, "http"), Count(html, "xmlns=\"http://www.w3.org/2000/svg\""));  // SVG namespace only
}

TEST(HtmlReportTest, CorridorIsOneRingOfSixteenVertices) {
  nlohmann::json c = CertifiedCertificate();
  c["safe_set"]["wkt"] = kCorridorWkt;
  const std::string html = RenderHtml(c);
  EXPECT_EQ(Count(html, "<svg"), 2);  // the safe set and the clearance number line
  EXPECT_EQ(Count(html, "<path"), 1);
  const auto d = Attributes(html, "path", "d");
  ASSERT_EQ(d.size(), 1u);
  EXPECT_EQ(PathVertices(d[0]), 16);
  EXPECT_EQ(Count(html, "class=\"ring outer\""), 1);
  EXPECT_EQ(Count(html, "class=\"ring hole\""), 0);
  EXPECT_NE(html.find("1 polygon, 1 ring"), std::string::npos);
  // World y = 8 (top) is above world y = -8 (bottom): the y axis is flipped.
  const std::regex first("M([0-9.]+) ([0-9.]+)");  // vertex (-8, -8)
  std::smatch m;
  ASSERT_TRUE(std::regex_search(d[0], m, first));
  EXPECT_GT(std::stod(m[2]), 300.0);
}

TEST(HtmlReportTest, SquareWithHoleIsTwoRings) {
  nlohmann::json c = CertifiedCertificate();
  c["safe_set"]["wkt"] = kSquareWithHoleWkt;
  c.erase("center_point");
  c["properties"]["center_preimage"]["preimage_world"] = {2.0, 2.0};
  c["properties"]["boundary_clearance"]["witness"]["x_world"] = {5.0, 10.0};
  const std::string html = RenderHtml(c);
  EXPECT_TRUE(WellFormed(html, true));
  EXPECT_EQ(Count(html, "<path"), 2);
  EXPECT_EQ(Count(html, "class=\"ring outer\""), 1);
  EXPECT_EQ(Count(html, "class=\"ring hole\""), 1);
  const auto d = Attributes(html, "path", "d");
  ASSERT_EQ(d.size(), 2u);
  EXPECT_EQ(PathVertices(d[0]), 4);
  EXPECT_EQ(PathVertices(d[1]), 4);
  // Without a centre point the star marks g^-1(c).
  EXPECT_NE(html.find("g^-1(c) (2.0, 2.0)"), std::string::npos);
}

TEST(HtmlReportTest, MultiPolygonIslandIsPaintedAfterTheHole) {
  nlohmann::json c = CertifiedCertificate();
  // The island (second polygon) sits in the first polygon's hole; list it first.
  c["safe_set"]["wkt"] =
      "MULTIPOLYGON (((4.5 4.5, 5.5 4.5, 5.5 5.5, 4.5 5.5, 4.5 4.5)), "
      "((0 0, 10 0, 10 10, 0 10, 0 0), (3 3, 3 7, 7 7, 7 3, 3 3)))";
  const std::string html = RenderHtml(c);
  EXPECT_TRUE(WellFormed(html, true));
  EXPECT_EQ(Count(html, "<path"), 3);
  const auto polygon = Attributes(html, "path", "data-polygon");
  ASSERT_EQ(polygon.size(), 3u);
  EXPECT_EQ(polygon[0], "1");  // outer of the big polygon
  EXPECT_EQ(polygon[1], "1");  // its hole
  EXPECT_EQ(polygon[2], "0");  // the island, over the hole
  EXPECT_NE(html.find("2 polygons, 3 rings"), std::string::npos);
}

TEST(HtmlReportTest, WitnessCrossCentreStarAndXPrimeCurve) {
  nlohmann::json c = ViolatedCertificate();
  c["safe_set"]["wkt"] = kCorridorWkt;
  c["figures"]["x_prime_boundary_world"] = {{-1, 5}, {1, 5}, {1, 7}, {-1, 7}};
  c["figures"]["boundary_samples"] = {{-8, -8}, {8, 8}, {0, 8}};
  const std::string html = RenderHtml(c);
  EXPECT_TRUE(WellFormed(html, true));
  EXPECT_NE(html.find("class=\"banner verdict-violated\""), std::string::npos);
  EXPECT_NE(html.find(">VIOLATED<"), std::string::npos);
  EXPECT_NE(html.find("r = 0.6"), std::string::npos);
  // Red cross: two lines in the witness group, labelled with the value.
  EXPECT_EQ(Count(html, "<g class=\"witness\">"), 1);
  EXPECT_NE(html.find("witness |g(x) - c| = 0.5175166364506141"), std::string::npos);
  EXPECT_EQ(Count(html, "<polygon class=\"center\""), 1);
  EXPECT_NE(html.find("centre point x_c (0.0, 6.0)"), std::string::npos);
  const auto xp = Attributes(html, "polygon", "points");
  ASSERT_GE(xp.size(), 1u);
  EXPECT_EQ(Count(html, "<polygon class=\"x-prime\""), 1);
  EXPECT_EQ(Count(html, "<circle class=\"sample\""), 3);
  // The curve did not add paths: still one per ring.
  EXPECT_EQ(Count(html, "<path"), 1);
  EXPECT_NE(html.find("status-violated"), std::string::npos);
}

TEST(HtmlReportTest, InconclusiveBanner) {
  nlohmann::json c = CertifiedCertificate();
  c["verdict"] = "inconclusive";
  c["properties"]["boundary_clearance"]["status"] = "inconclusive";
  const std::string html = RenderHtml(c);
  EXPECT_NE(html.find("class=\"banner verdict-inconclusive\""), std::string::npos);
  EXPECT_NE(html.find(">INCONCLUSIVE<"), std::string::npos);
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
  EXPECT_NE(html.find("value 0.9375"), std::string::npos);
  EXPECT_NE(html.find("id=\"property-local_lipschitz\""), std::string::npos);
  EXPECT_NE(html.find("status status-inconclusive"), std::string::npos);
  EXPECT_NE(html.find("[3.25, 4.5]"), std::string::npos);
  EXPECT_NE(html.find("budget exhausted"), std::string::npos);
  EXPECT_NE(html.find("2.50 s"), std::string::npos);
  // A number line for each property with both bounds; the radius only on the clearance.
  EXPECT_NE(html.find("id=\"figure-bounds-boundary_clearance\""), std::string::npos);
  EXPECT_NE(html.find("id=\"figure-bounds-local_lipschitz\""), std::string::npos);
  EXPECT_EQ(Count(html, "class=\"radius-label\""), 1);
}

TEST(HtmlReportTest, NoGeometryAndBadWktDoNotThrow) {
  nlohmann::json c = CertifiedCertificate();
  c.erase("center_point");
  c["properties"].erase("center_preimage");
  c["properties"]["boundary_clearance"].erase("witness");
  std::string html = RenderHtml(c);
  EXPECT_EQ(Count(html, "<svg"), 1);  // the number line only
  EXPECT_NE(html.find("figure omitted"), std::string::npos);

  c = CertifiedCertificate();
  c["safe_set"]["wkt"] = "POLYGON ((0 0, 1 0))";
  html = RenderHtml(c);
  EXPECT_TRUE(WellFormed(html, true));
  EXPECT_NE(html.find("could not be drawn"), std::string::npos);
  EXPECT_EQ(Count(html, "<path"), 0);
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
  EXPECT_EQ(internal::EscapeXml("a\x01" "b"), "a\xEF\xBF\xBD" "b");
  EXPECT_EQ(internal::EscapeXml("\xC3\xA9"), "\xC3\xA9");          // é kept
  EXPECT_EQ(internal::EscapeXml("\xC3"), "\xEF\xBF\xBD");          // truncated
  EXPECT_EQ(internal::EscapeXml("\xED\xA0\x80"), "\xEF\xBF\xBD\xEF\xBF\xBD\xEF\xBF\xBD");  // surrogate
  EXPECT_EQ(internal::EscapeXml("\t\n"), "\t\n");
}

}  // namespace
}  // namespace diffeocert::reports
