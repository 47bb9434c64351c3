// The JUnit report: a well-formed document, one testcase per property,
// failures for violated properties and errors for inconclusive ones.
#include <diffeocert/reports/junit_report.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>

#include "tests/reports/report_test_support.h"
#include <diffeocert/src/error.h>

namespace diffeocert::reports {
namespace {

using testing::Attributes;
using testing::CertifiedCertificate;
using testing::Count;
using testing::ViolatedCertificate;
using testing::WellFormed;
using testing::WithExtraProperties;

// failures="N" of the <testsuite>.
std::string SuiteAttr(const std::string& xml, const std::string& attr) {
  const auto v = Attributes(xml, "testsuite", attr);
  return v.size() == 1 ? v[0] : "<" + std::to_string(v.size()) + " testsuites>";
}

TEST(JunitReportTest, CertifiedPassesWithBoundsInSystemOut) {
  const std::string xml = RenderJunit(CertifiedCertificate());
  EXPECT_TRUE(WellFormed(xml));
  EXPECT_EQ(xml.rfind("<?xml version=\"1.0\" encoding=\"UTF-8\"?>", 0), 0u);
  EXPECT_EQ(Count(xml, "<testsuite "), 1);
  EXPECT_EQ(Attributes(xml, "testsuite", "name"),
            std::vector<std::string>{"diffeocert ../shared/testvectors/tv_uneven.safetensors"});
  // The two properties of the certificate, and the six it did not run (skipped, not absent).
  EXPECT_EQ(SuiteAttr(xml, "tests"), "8");
  EXPECT_EQ(SuiteAttr(xml, "failures"), "0");
  EXPECT_EQ(SuiteAttr(xml, "errors"), "0");
  EXPECT_EQ(SuiteAttr(xml, "skipped"), "6");
  EXPECT_EQ(Count(xml, "<failure"), 0);
  EXPECT_EQ(Count(xml, "<error"), 0);
  const std::string id = "diffeocert.shared_testvectors_tv_uneven.";
  EXPECT_EQ(
      Attributes(xml, "testcase", "classname"),
      (std::vector<std::string>{id + "barrier", id + "boundary_clearance", id + "center_preimage", id + "coverage",
                                id + "gradient_flow", id + "lipschitz", id + "stability", id + "velocity"}));
  EXPECT_EQ(Attributes(xml, "skipped", "message"), std::vector<std::string>(6, "not run: not in this certificate"));
  EXPECT_EQ(Attributes(xml, "testcase", "time")[1], "0.174564");  // boundary_clearance, after barrier
  EXPECT_EQ(Count(xml, "<system-out>"), 2);
  EXPECT_NE(xml.find("lower_bound: 0.5175166364225193\nupper_bound: 0.5175166364787085\nradius: 0.5175166364225193"),
            std::string::npos);
  EXPECT_NE(xml.find("<property name=\"verdict\" value=\"certified\"/>"), std::string::npos);
  EXPECT_NE(xml.find("63b56638cdf4267a3eed262ca881564648afe1186316a3c80ab77ac633f1ac47"), std::string::npos);
}

TEST(JunitReportTest, SeveralModelsInOnePipelineDoNotCollide) {
  nlohmann::json a = CertifiedCertificate(), b = CertifiedCertificate();
  a["model"]["path"] = "models/a/planner.safetensors";
  b["model"]["path"] = "models/b/planner.safetensors";
  b["property_name"] = "room";
  const std::string xa = RenderJunit(a), xb = RenderJunit(b);
  EXPECT_EQ(Attributes(xa, "testsuite", "name"), std::vector<std::string>{"diffeocert models/a/planner.safetensors"});
  EXPECT_EQ(Attributes(xb, "testsuite", "name"),
            std::vector<std::string>{"diffeocert models/b/planner.safetensors [room]"});
  EXPECT_EQ(Attributes(xa, "testcase", "classname")[1], "diffeocert.models_a_planner.boundary_clearance");
  EXPECT_EQ(Attributes(xb, "testcase", "classname")[1], "diffeocert.models_b_planner.room.boundary_clearance");
}

// Issue 28: absolute paths made class names that differ between machines and checkouts.
TEST(JunitReportTest, ClassNamesCarryNoAbsolutePath) {
  nlohmann::json inside = CertifiedCertificate(), outside = CertifiedCertificate();
  inside["model"]["path"] = (std::filesystem::current_path() / "models/a/planner.safetensors").string();
  outside["model"]["path"] = "/nonexistent-diffeocert-root/ci/job-17/planner.safetensors";
  EXPECT_EQ(Attributes(RenderJunit(inside), "testcase", "classname")[1],
            "diffeocert.models_a_planner.boundary_clearance");  // relative to the working directory
  EXPECT_EQ(Attributes(RenderJunit(outside), "testcase", "classname")[1],
            "diffeocert.planner.boundary_clearance");  // elsewhere: the file name
}

TEST(JunitReportTest, SkippedPropertyIsSkippedNotPassed) {
  nlohmann::json c = CertifiedCertificate();
  c["properties"]["coverage"] = {
      {"status", "skipped"}, {"statement", "area(X') / area(X_safe)"}, {"detail", "not requested"}};
  for (const char* name : {"lipschitz", "velocity", "stability", "barrier", "gradient_flow"})
    c["properties"][name] = {{"status", "certified"}, {"statement", name}};
  const std::string xml = RenderJunit(c);
  EXPECT_TRUE(WellFormed(xml));
  EXPECT_EQ(SuiteAttr(xml, "tests"), "8");
  EXPECT_EQ(SuiteAttr(xml, "skipped"), "1");
  EXPECT_EQ(Attributes(xml, "skipped", "message"), std::vector<std::string>{"not run: not requested"});
}

TEST(JunitReportTest, ViolatedIsAFailureWithTheWitness) {
  const std::string xml = RenderJunit(ViolatedCertificate());
  EXPECT_TRUE(WellFormed(xml));
  EXPECT_EQ(SuiteAttr(xml, "failures"), "1");
  EXPECT_EQ(SuiteAttr(xml, "errors"), "0");
  EXPECT_EQ(Count(xml, "<failure "), 1);
  const auto message = Attributes(xml, "failure", "message");
  ASSERT_EQ(message.size(), 1u);
  EXPECT_EQ(message[0].rfind("violated: ", 0), 0u);
  EXPECT_NE(message[0].find("witness x_world=(-0.5771090553732456, 8.0) value=0.5175166364506141"), std::string::npos);
  EXPECT_NE(message[0].find("r = 0.6"), std::string::npos);
  EXPECT_NE(message[0].find("|g(x) - c|"), std::string::npos);
  // No extra verdict testcase: the violated property already fails.
  EXPECT_EQ(Count(xml, "<testcase "), 8);  // + coverage, lipschitz, velocity, stability, barrier, gradient_flow
}

TEST(JunitReportTest, CountsMatchTheStatuses) {
  nlohmann::json c = WithExtraProperties(ViolatedCertificate());
  c["properties"]["center_preimage"]["status"] = "inconclusive";
  const std::string xml = RenderJunit(c);
  EXPECT_TRUE(WellFormed(xml));
  int violated = 0, inconclusive = 0;
  for (const auto& [name, p] : c["properties"].items()) {
    violated += p["status"] == "violated";
    inconclusive += p["status"] == "inconclusive";
  }
  EXPECT_EQ(violated, 1);
  EXPECT_EQ(inconclusive, 2);
  EXPECT_EQ(Count(xml, "<testcase "), 9);  // + lipschitz, velocity, stability, barrier, gradient_flow: skipped
  EXPECT_EQ(Count(xml, "<failure "), violated);
  EXPECT_EQ(Count(xml, "<error "), inconclusive);
  EXPECT_EQ(SuiteAttr(xml, "tests"), "9");
  EXPECT_EQ(SuiteAttr(xml, "failures"), std::to_string(violated));
  EXPECT_EQ(SuiteAttr(xml, "errors"), std::to_string(inconclusive));
  EXPECT_EQ(SuiteAttr(xml, "skipped"), "5");
  EXPECT_EQ(Count(xml, "<skipped"), 5);
  for (const auto& m : Attributes(xml, "error", "message")) EXPECT_EQ(m.rfind("inconclusive: ", 0), 0u) << m;
  EXPECT_NE(xml.find("classname=\"diffeocert.shared_testvectors_tv_uneven.coverage\""), std::string::npos);
  EXPECT_NE(xml.find("classname=\"diffeocert.shared_testvectors_tv_uneven.local_lipschitz\""), std::string::npos);
  EXPECT_NE(xml.find("budget exhausted"), std::string::npos);
  // "measured" passes with its value in system-out.
  EXPECT_NE(xml.find("value: 0.9375"), std::string::npos);
}

TEST(JunitReportTest, UnknownStatusIsAnError) {
  nlohmann::json c = CertifiedCertificate();
  c["properties"]["future"] = {{"status", "pending"}, {"statement", "s"}};
  c["properties"]["nostatus"] = nlohmann::json::object();
  const std::string xml = RenderJunit(c);
  EXPECT_TRUE(WellFormed(xml));
  EXPECT_EQ(SuiteAttr(xml, "errors"), "2");
  EXPECT_NE(xml.find("message=\"unknown status &quot;pending&quot;: s\""), std::string::npos);
}

TEST(JunitReportTest, VerdictWithoutAFailingPropertyStillFails) {
  nlohmann::json c = CertifiedCertificate();
  c["verdict"] = "inconclusive";
  c["explanation"] = "search budget exhausted";
  c.erase("properties");
  std::string xml = RenderJunit(c);
  EXPECT_TRUE(WellFormed(xml));
  EXPECT_EQ(SuiteAttr(xml, "errors"), "1");
  EXPECT_NE(xml.find("classname=\"diffeocert.shared_testvectors_tv_uneven.verdict\""), std::string::npos);
  c["verdict"] = "violated";
  xml = RenderJunit(c);
  EXPECT_EQ(SuiteAttr(xml, "failures"), "1");
  EXPECT_EQ(SuiteAttr(xml, "tests"), "9");  // verdict + the eight core properties, skipped
}

TEST(JunitReportTest, EscapesNamesAndMessages) {
  nlohmann::json c = ViolatedCertificate();
  c["model"]["path"] = "a<b>&\"c\".safetensors";
  c["properties"]["boundary_clearance"]["statement"] = "<x> & 'y'\nnext line ]]>";
  c["properties"]["we\"ird<name>"] = {{"status", "violated"}, {"statement", "\x01 control"}};
  const std::string xml = RenderJunit(c);
  EXPECT_TRUE(WellFormed(xml));
  EXPECT_EQ(xml.find("a<b>"), std::string::npos);
  EXPECT_EQ(xml.find('\x01'), std::string::npos);
  EXPECT_NE(xml.find("value=\"a&lt;b&gt;&amp;&quot;c&quot;.safetensors\""), std::string::npos);
  EXPECT_NE(xml.find("classname=\"diffeocert.a_b___c_.we&quot;ird&lt;name&gt;\""), std::string::npos);
  EXPECT_NE(xml.find("violated: &lt;x&gt; &amp; &#39;y&#39; next line ]]&gt;"), std::string::npos);
  EXPECT_EQ(SuiteAttr(xml, "failures"), "2");
}

TEST(JunitReportTest, RejectsWhatIsNotACertificate) {
  EXPECT_THROW(RenderJunit(nlohmann::json{{"verdict", "certified"}}), Error);
}

// Issue 28: one "certified" S9 row read as if the plain gradient flow were
// safe, while its own text said the flow leaves X'. Two testcases now: the
// planner's natural gradient flow (in the verdict) and the comparison (which
// passes whatever it finds: it is no claim about the planner).
TEST(JunitReportTest, GradientFlowIsTwoTestcases) {
  nlohmann::json c = CertifiedCertificate();
  c["properties"]["gradient_flow"] = nlohmann::json::parse(R"({
    "status": "certified", "statement": "S9", "seconds": 0.25,
    "natural_gradient": {"status": "certified", "max_outward_sampled": -0.5},
    "gradient": {"status": "violated", "max_outward": 0.75,
                 "witness": {"boundary_world": [1.5, 2.0], "goal_world": [0.0, 6.0]}}})");
  const std::string xml = RenderJunit(c);
  EXPECT_TRUE(WellFormed(xml));
  EXPECT_EQ(SuiteAttr(xml, "tests"), "9");  // the eight of a certificate, gradient_flow as two
  EXPECT_EQ(SuiteAttr(xml, "failures"), "0");
  EXPECT_EQ(SuiteAttr(xml, "errors"), "0");
  const std::string id = "diffeocert.shared_testvectors_tv_uneven.";
  const auto names = Attributes(xml, "testcase", "classname");
  EXPECT_NE(std::find(names.begin(), names.end(), id + "gradient_flow.natural_gradient"), names.end());
  EXPECT_NE(std::find(names.begin(), names.end(), id + "gradient_flow.gradient"), names.end());
  EXPECT_EQ(std::find(names.begin(), names.end(), id + "gradient_flow"), names.end());
  EXPECT_NE(xml.find("&quot;comparison_status&quot;: &quot;violated&quot;"), std::string::npos) << xml;
  EXPECT_NE(xml.find("a comparison outside the verdict"), std::string::npos);
  // A violated natural gradient flow is a failure.
  c["properties"]["gradient_flow"]["natural_gradient"]["status"] = "violated";
  EXPECT_EQ(SuiteAttr(RenderJunit(c), "failures"), "1");
}

}  // namespace
}  // namespace diffeocert::reports
