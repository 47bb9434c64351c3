// The renderers on real certificates from the safety gate (tv_uneven on the
// corridor), with the safe set's WKT added as the CLI will add it.
#include <gtest/gtest.h>

#include "tests/reports/report_test_support.h"
#include "tests/support/test_support.h"
#include <diffeocert/geometry/safe_set.h>
#include <diffeocert/reports/certificate_json.h>
#include <diffeocert/reports/html_report.h>
#include <diffeocert/reports/junit_report.h>
#include <diffeocert/reports/markdown_report.h>
#include <diffeocert/reports/report_util.h>
#include <diffeocert/src/load_map.h>
#include <diffeocert/verify/certificate.h>

namespace diffeocert::reports {
namespace {

using testing::Attributes;
using testing::Count;
using testing::WellFormed;

nlohmann::json RealCertificate(std::optional<double> radius) {
  const std::string model = diffeocert::testing::TestVector("tv_uneven.safetensors");
  const auto map = LoadMap(model);
  const geometry::SafeSet set = geometry::SafeSet::Corridor();
  verify::CertifyRequest q;
  q.map = map.get();
  q.safe_set = &set;
  q.normalization = Normalization::Identity(2);
  q.normalization = geometry::CorridorScenario::ModelNormalization();
  q.center_point_world = geometry::CorridorScenario::TrainingGoal();
  q.radius = radius;
  q.clearance.run_search = false;
  const verify::Certificate cert = verify::Certify(q);
  InputDescription in;
  in.model_path = model;
  in.model_sha256 = "0123abcd";
  in.architecture = {{"kind", "bilipnet"}};
  in.safe_set_source = "scenario:corridor";
  in.safe_set_sha256 = "4567ef";
  in.safe_set_area = set.Area();
  nlohmann::json j = CertificateToJson(cert, in);
  j["safe_set"]["wkt"] = set.ToWkt();
  return j;
}

TEST(RealCertificateTest, CertifiedAtTheMaximalRadius) {
  const nlohmann::json c = RealCertificate(std::nullopt);
  ASSERT_EQ(c["verdict"], "certified");
  const double lo = c["properties"]["boundary_clearance"]["lower_bound"].get<double>();

  const std::string html = RenderHtml(c);
  EXPECT_TRUE(WellFormed(html, true));
  EXPECT_NE(html.find("verdict-certified"), std::string::npos);
  EXPECT_NE(html.find("title=\"boundary_clearance.lower_bound = " + internal::FormatLowerExact(lo) +
                      "; boundary_clearance.upper_bound = "),
            std::string::npos);
  EXPECT_EQ(Count(html, "class=\"safe-set\""), 2);  // the world figure and the sigma_min raster's outline
  const auto d = Attributes(html, "path", "d");
  ASSERT_GE(d.size(), 1u);
  EXPECT_EQ(Count(d[0], "M") + Count(d[0], "L"), 16);
  EXPECT_NE(html.find("class=\"witness\""), std::string::npos);
  EXPECT_NE(html.find("class=\"centre\""), std::string::npos);

  const std::string xml = RenderJunit(c);
  EXPECT_TRUE(WellFormed(xml));
  EXPECT_EQ(Count(xml, "<failure"), 0);
  EXPECT_EQ(Count(xml, "<error"), 0);
  // One testcase a property, S9's two statements (the natural gradient flow, the plain one compared) two.
  const bool s9_split = c["properties"].contains("gradient_flow") &&
                        c["properties"]["gradient_flow"].contains("natural_gradient") &&
                        c["properties"]["gradient_flow"].contains("gradient");
  EXPECT_EQ(Count(xml, "<testcase "), static_cast<int>(c["properties"].size()) + (s9_split ? 1 : 0));

  const std::string md = RenderMarkdown(c);
  EXPECT_NE(md.find("CERTIFIED"), std::string::npos);
  EXPECT_NE(md.find("r\\* in \\[" + internal::FormatLower(lo, 5) + ", "), std::string::npos) << md;
}

TEST(RealCertificateTest, ViolatedAtPointSix) {
  const nlohmann::json c = RealCertificate(0.6);
  ASSERT_EQ(c["verdict"], "violated");
  const std::string xml = RenderJunit(c);
  EXPECT_TRUE(WellFormed(xml));
  EXPECT_EQ(Count(xml, "<failure "), 1);
  EXPECT_EQ(Count(xml, "<error "), 0);
  EXPECT_EQ(Attributes(xml, "testsuite", "failures"), std::vector<std::string>{"1"});
  const std::string html = RenderHtml(c);
  EXPECT_TRUE(WellFormed(html, true));
  EXPECT_NE(html.find("verdict-violated"), std::string::npos);
  EXPECT_NE(html.find("Not safe at r = 0.6"), std::string::npos);
}

}  // namespace
}  // namespace diffeocert::reports
