// The Markdown summary: verdict words, one table row per property, witness,
// input hashes, escaping.
#include "reports/markdown_report.h"

#include <gtest/gtest.h>

#include <sstream>

#include "src/error.h"
#include "tests/reports/report_test_support.h"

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

TEST(MarkdownReportTest, CertifiedSummary) {
  const std::string md = RenderMarkdown(CertifiedCertificate());
  EXPECT_EQ(md.rfind("## diffeocert certificate: CERTIFIED\n", 0), 0u);
  EXPECT_NE(md.find("**Verdict: certified** at radius r = 0.5175166364225193"), std::string::npos);
  EXPECT_NE(md.find("| Property | Status | Statement | Bounds | Method | Time |"), std::string::npos);
  const auto rows = RowsStartingWith(md, "boundary\\_clearance");
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_NE(rows[0].find("| certified |"), std::string::npos);
  EXPECT_NE(rows[0].find("[0.5175166364225193, 0.5175166364787085]"), std::string::npos);
  EXPECT_NE(rows[0].find("exact-relu-sweep"), std::string::npos);
  EXPECT_NE(rows[0].find("\\|g(x) - c\\|"), std::string::npos);  // pipes escaped inside the cell
  EXPECT_EQ(Count(rows[0], " | "), 5);  // 6 cells, 5 inner separators: no stray pipe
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

TEST(MarkdownReportTest, OneRowPerPropertyIncludingNewOnes) {
  nlohmann::json c = WithExtraProperties(ViolatedCertificate());
  const std::string md = RenderMarkdown(c);
  EXPECT_EQ(md.rfind("## diffeocert certificate: VIOLATED\n", 0), 0u);
  for (const auto& [name, p] : c["properties"].items())
    EXPECT_EQ(RowsStartingWith(md, EscapeMarkdown(name)).size(), 1u) << name;
  EXPECT_NE(RowsStartingWith(md, "coverage")[0].find("| measured |"), std::string::npos);
  EXPECT_NE(RowsStartingWith(md, "coverage")[0].find("value 0.9375"), std::string::npos);
  EXPECT_NE(RowsStartingWith(md, "local\\_lipschitz")[0].find("| inconclusive |"), std::string::npos);
  EXPECT_NE(RowsStartingWith(md, "boundary\\_clearance")[0].find("| violated |"), std::string::npos);
  EXPECT_NE(md.find("**local\\_lipschitz**: budget exhausted."), std::string::npos);
}

TEST(MarkdownReportTest, EscapesPathsAndTableBreakers) {
  nlohmann::json c = CertifiedCertificate();
  c["model"]["path"] = "a<b>&\"c\"|x\n`y`.safetensors";
  const std::string md = RenderMarkdown(c);
  const auto rows = RowsStartingWith(md, "Model");
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_EQ(rows[0], "| Model | a\\<b\\>\\&\"c\"\\|x \\`y\\`.safetensors |");
  EXPECT_EQ(md.find("<b>"), std::string::npos);
}

TEST(MarkdownReportTest, RejectsWhatIsNotACertificate) {
  EXPECT_THROW(RenderMarkdown(nlohmann::json("text")), Error);
}

}  // namespace
}  // namespace diffeocert::reports
