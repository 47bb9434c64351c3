// The Markdown summary: verdict words, one table row per property, witness,
// input hashes, escaping.
#include <diffeocert/reports/markdown_report.h>

#include <gtest/gtest.h>

#include <sstream>

#include "tests/reports/report_test_support.h"
#include <diffeocert/src/error.h>

namespace diffeocert::reports {
namespace {

using testing::CertifiedCertificate;
using testing::Count;
using testing::ViolatedCertificate;
using testing::WithExtraProperties;

std::vector<std::string> Lines(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) out.push_back(line);
  return out;
}

// Table rows (lines starting with "| <name> |").
std::vector<std::string> RowsStartingWith(const std::string& md, const std::string& cell) {
  std::vector<std::string> out;
  for (const auto& l : Lines(md))
    if (l.rfind("| " + cell + " |", 0) == 0) out.push_back(l);
  return out;
}

TEST(MarkdownReportTest, CertifiedSummaryNamesTheModelAndTheNumbers) {
  nlohmann::json c = CertifiedCertificate();
  c["world_unit"] = "m";
  c["property_name"] = "corridor-safety";
  c["properties"]["coverage"] = {{"status", "measured"},
                                 {"statement", "area(X') / area(X_safe)"},
                                 {"value", 0.9815840123},
                                 {"area_x_prime", 157.0534},
                                 {"area_safe_set", 160.0}};
  const std::string md = RenderMarkdown(c);
  EXPECT_EQ(md.rfind("## diffeocert: CERTIFIED for ../shared/testvectors/tv\\_uneven.safetensors\n\n"
                     "Property **corridor-safety**, safe set: the built-in corridor scenario (160 m^2).\n\n"
                     "Proved safe: every point",
                     0),
            0u)
      << md;
  EXPECT_NE(md.find("| radius r | 0.51751 (z-space) |  |"), std::string::npos);  // a lower bound: down
  EXPECT_NE(md.find("| coverage area(X') / area(X\\_safe) | 98.16% of the safe set (157.05 of 160 m^2) | measured |"),
            std::string::npos);
  EXPECT_EQ(md.find("Next step"), std::string::npos);
  EXPECT_NE(md.find("| Property | Status | Result | Method | Time |"), std::string::npos);
  const auto rows = RowsStartingWith(md, "boundary\\_clearance");
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_NE(rows[0].find("| certified | r\\* in \\[0.51751, 0.51752\\] (relative gap 1.1e-10) | exact-relu-sweep | "
                         "0.175 s |"),
            std::string::npos)
      << rows[0];
  EXPECT_EQ(Count(rows[0], " | "), 4);  // 5 cells, 4 inner separators: no stray pipe
  EXPECT_EQ(RowsStartingWith(md, "center\\_preimage").size(), 1u);
  EXPECT_NE(md.find("**Witness** (boundary\\_clearance): x = (-0.5771090553732456, 8.0) in world coordinates, "
                    "value 0.5175166364506141."),
            std::string::npos);
  EXPECT_NE(md.find("| Model sha256 | `63b56638cdf4267a3eed262ca881564648afe1186316a3c80ab77ac633f1ac47` |"),
            std::string::npos);
  EXPECT_NE(md.find("| Safe set sha256 | `01d5cb39b263a8fab59e91a7139cb7df258a25abd167f6186f78e1ce50e01cdc` |"),
            std::string::npos);
  EXPECT_NE(md.find("diffeocert 0.1.0"), std::string::npos);
  // Emoji-free: plain ASCII throughout for this certificate.
  for (unsigned char ch : md) EXPECT_LT(ch, 0x80);
}

TEST(MarkdownReportTest, CertifiedConstantsWhenPresent) {
  const std::string md = RenderMarkdown(testing::WithPlannedConstants(CertifiedCertificate()));
  EXPECT_NE(md.find("| planner speed \\|xdot\\| | \\<= 27410 m/s at lambda = 1 | certified |"), std::string::npos);
  EXPECT_NE(md.find("| overshoot constant kappa | \\<= 2.897e+05 | certified |"), std::string::npos);
  EXPECT_NE(md.find("| sigma\\_min(G) on X' | \\>= 0.001271 | certified |"), std::string::npos);
}

TEST(MarkdownReportTest, OneRowPerPropertyAndANextStep) {
  nlohmann::json c = WithExtraProperties(ViolatedCertificate());
  const std::string md = RenderMarkdown(c);
  EXPECT_EQ(md.rfind("## diffeocert: VIOLATED for ", 0), 0u);
  for (const auto& [name, p] : c["properties"].items())
    EXPECT_EQ(RowsStartingWith(md, EscapeMarkdown(name)).size(), 1u) << name;
  EXPECT_NE(RowsStartingWith(md, "coverage")[0].find("| measured | 93.75% of the safe set |"), std::string::npos);
  EXPECT_NE(RowsStartingWith(md, "local\\_lipschitz")[0].find("| inconclusive | \\[3.25, 4.5\\] |"), std::string::npos);
  EXPECT_NE(RowsStartingWith(md, "boundary\\_clearance")[0].find("| violated |"), std::string::npos);
  EXPECT_NE(md.find("**local\\_lipschitz**: budget exhausted."), std::string::npos);
  EXPECT_NE(md.find("**Next step:** Certify a smaller radius (anything below 0.51751 is provably safe; --radius max "
                    "picks the largest), or retrain with more boundary and unsafe samples near the witness "
                    "(-0.5771, 8) world units."),
            std::string::npos)
      << md;
}

TEST(MarkdownReportTest, EscapesPathsAndTableBreakers) {
  nlohmann::json c = CertifiedCertificate();
  c["model"]["path"] = "a<b>&\"c\"|x\n`y`.safetensors";
  const std::string md = RenderMarkdown(c);
  const auto rows = RowsStartingWith(md, "Model");
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_EQ(rows[0], "| Model | a\\<b\\>\\&\"c\"\\|x \\`y\\`.safetensors |");
  EXPECT_EQ(md.find("<b>"), std::string::npos);
  EXPECT_EQ(md.rfind("## diffeocert: CERTIFIED for a\\<b\\>\\&\"c\"\\|x \\`y\\`.safetensors\n", 0), 0u);
}

TEST(MarkdownReportTest, RejectsWhatIsNotACertificate) { EXPECT_THROW(RenderMarkdown(nlohmann::json("text")), Error); }

}  // namespace
}  // namespace diffeocert::reports

namespace diffeocert::reports {
namespace {

// The planner's S9 entry (shape of certify's output on the shipped model): both
// flows in one result cell, the long method cut to its first clause.
TEST(MarkdownReportTest, GradientFlowRowSaysWhichFlowIsInvariant) {
  nlohmann::json c = testing::CertifiedCertificate();
  c["world_unit"] = "m";
  c["properties"]["gradient_flow"] = nlohmann::json::parse(R"({
    "status": "certified", "statement": "S9", "seconds": 1.2,
    "method": "boundary of X' by the angle, x = g^{-1}(c + r (cos a, sin a)); dense batched samples",
    "natural_gradient": {"status": "certified"},
    "gradient": {"status": "violated", "max_outward": 15.798931979767165,
                 "witness": {"boundary_world": [-2.022012344624944, -7.918489806683625]}}})");
  const std::string md = RenderMarkdown(c);
  // Two claims, two rows: the planner's flow proved, the plain gradient flow a comparison that fails.
  const auto rows = RowsStartingWith(md, "gradient\\_flow.natural\\_gradient"),
             plain = RowsStartingWith(md, "gradient\\_flow.gradient");
  ASSERT_EQ(rows.size(), 1u) << md;
  ASSERT_EQ(plain.size(), 1u) << md;
  EXPECT_TRUE(RowsStartingWith(md, "gradient\\_flow").empty());
  EXPECT_EQ(rows[0],
            "| gradient\\_flow.natural\\_gradient | certified | X' invariant (proved by an identity, no rounding "
            "enters) | boundary of X' by the angle... | 1.20 s |")
      << md;
  EXPECT_EQ(plain[0],
            "| gradient\\_flow.gradient | violated | no: it leaves X' at (-2.022, -7.918) m (outward speed \\>= 15.7); "
            "why the planner uses the natural gradient | boundary of X' by the angle... |  |")
      << md;
}

}  // namespace
}  // namespace diffeocert::reports
