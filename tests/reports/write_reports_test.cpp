// WriteReports: renders first, then writes atomically; nothing is written
// when rendering or a path check fails.
#include <diffeocert/reports/write_reports.h>

#include <gtest/gtest.h>

#include <filesystem>

#include "tests/reports/report_test_support.h"
#include "tests/support/test_support.h"
#include <diffeocert/reports/figures.h>
#include <diffeocert/reports/html_report.h>
#include <diffeocert/reports/junit_report.h>
#include <diffeocert/reports/markdown_report.h>
#include <diffeocert/src/error.h>
#include <diffeocert/src/safetensors.h>

namespace diffeocert::reports {
namespace {

namespace fs = std::filesystem;
using testing::CertifiedCertificate;

std::vector<std::string> Entries(const std::string& dir) {
  std::vector<std::string> out;
  for (const auto& e : fs::directory_iterator(dir)) out.push_back(e.path().filename().string());
  std::sort(out.begin(), out.end());
  return out;
}

TEST(WriteReportsTest, WritesEveryRequestedReport) {
  const std::string dir = diffeocert::testing::TempDir();
  const nlohmann::json c = CertifiedCertificate();
  ReportPaths paths{dir + "/c.json", dir + "/c.html", dir + "/c.xml", dir + "/c.md"};
  WriteReports(c, paths);
  EXPECT_EQ(Entries(dir), (std::vector<std::string>{"c.html", "c.json", "c.md", "c.xml"}));
  EXPECT_EQ(nlohmann::json::parse(ReadFileToString(paths.json)), c);
  EXPECT_EQ(ReadFileToString(paths.json), c.dump(1) + "\n");
  EXPECT_EQ(ReadFileToString(paths.html), RenderHtml(c));
  EXPECT_EQ(ReadFileToString(paths.junit), RenderJunit(c));
  EXPECT_EQ(ReadFileToString(paths.markdown), RenderMarkdown(c));
  fs::remove_all(dir);
}

TEST(WriteReportsTest, OnlyRequestedOnesAndOverwrite) {
  const std::string dir = diffeocert::testing::TempDir();
  WriteFileAtomically(dir + "/r.md", "old");
  ReportPaths paths;
  paths.markdown = dir + "/r.md";
  WriteReports(CertifiedCertificate(), paths);
  EXPECT_EQ(Entries(dir), std::vector<std::string>{"r.md"});
  EXPECT_EQ(ReadFileToString(dir + "/r.md"), RenderMarkdown(CertifiedCertificate()));
  WriteReports(CertifiedCertificate(), ReportPaths{});  // nothing requested: nothing happens
  EXPECT_EQ(Entries(dir), std::vector<std::string>{"r.md"});
  fs::remove_all(dir);
}

TEST(WriteReportsTest, RenderingFailureWritesNothing) {
  const std::string dir = diffeocert::testing::TempDir();
  nlohmann::json bad = CertifiedCertificate();
  bad["schema"] = "something/else";
  ReportPaths paths{dir + "/c.json", dir + "/c.html", dir + "/c.xml", dir + "/c.md"};
  try {
    WriteReports(bad, paths);
    ADD_FAILURE() << "expected a data error";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ExitCode::kDataError);
  }
  // A string that is not UTF-8 makes the JSON dump fail: still nothing written.
  nlohmann::json not_utf8 = CertifiedCertificate();
  not_utf8["model"]["path"] = std::string("\xff\xfe.safetensors");
  try {
    WriteReports(not_utf8, paths);
    ADD_FAILURE() << "expected a data error";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ExitCode::kDataError);
  }
  EXPECT_TRUE(Entries(dir).empty());
  fs::remove_all(dir);
}

TEST(WriteReportsTest, BadPathsWriteNothing) {
  const std::string dir = diffeocert::testing::TempDir();
  ReportPaths missing{dir + "/c.json", dir + "/no/such/folder/c.html", "", ""};
  try {
    WriteReports(CertifiedCertificate(), missing);
    ADD_FAILURE() << "expected an error";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ExitCode::kCantCreate);  // an output problem: exit 73
    EXPECT_NE(std::string(e.what()).find("no/such/folder"), std::string::npos);
  }
  ReportPaths same{dir + "/c.out", "", dir + "/./c.out", ""};
  try {
    WriteReports(CertifiedCertificate(), same);
    ADD_FAILURE() << "expected an error";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ExitCode::kUsage);
  }
  ReportPaths two_stdout{"-", "", "", "-"};
  EXPECT_THROW(WriteReports(CertifiedCertificate(), two_stdout), Error);
  EXPECT_TRUE(Entries(dir).empty());
  fs::remove_all(dir);
}

TEST(WriteReportsTest, FiguresFolderGetsEachFigureAndLosesStaleOnes) {
  const std::string dir = diffeocert::testing::TempDir();
  const std::string figures = dir + "/figures";  // created by WriteReports
  ReportPaths paths;
  paths.figures = figures;
  const nlohmann::json violated = testing::WithLeak(testing::WithFigureData(testing::ViolatedCertificate()));
  WriteReports(violated, paths);
  EXPECT_EQ(Entries(figures), (std::vector<std::string>{"figure-clearance.svg", "figure-leak.svg", "figure-world.svg",
                                                        "figure-zspace.svg"}));
  for (const auto& f : RenderFigures(violated, "figure"))
    EXPECT_EQ(ReadFileToString(figures + "/" + f.file), StandaloneSvg(f));
  // A later certified run in the same folder: the leak figure of the violated run is gone.
  WriteReports(testing::WithFigureData(CertifiedCertificate()), paths);
  EXPECT_EQ(Entries(figures),
            (std::vector<std::string>{"figure-clearance.svg", "figure-world.svg", "figure-zspace.svg"}));
  // Other files in the folder are left alone.
  WriteFileAtomically(figures + "/notes.txt", "mine");
  WriteReports(CertifiedCertificate(), paths);
  EXPECT_TRUE(fs::exists(figures + "/notes.txt"));
  fs::remove_all(dir);
}

TEST(WriteReportsTest, FiguresFolderErrors) {
  const std::string dir = diffeocert::testing::TempDir();
  WriteFileAtomically(dir + "/file", "x");
  ReportPaths paths;
  paths.figures = dir + "/file";
  try {
    WriteReports(CertifiedCertificate(), paths);
    ADD_FAILURE() << "expected an error";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ExitCode::kCantCreate);
    EXPECT_NE(std::string(e.what()).find("needs a folder"), std::string::npos) << e.what();
  }
  paths.figures = dir + "/no/such/figures";
  EXPECT_THROW(CheckReportPaths(paths), Error);
  paths.figures = "-";
  EXPECT_THROW(CheckReportPaths(paths), Error);
  fs::remove_all(dir);
}

TEST(WriteReportsTest, StandardOutput) {
  ReportPaths paths;
  paths.markdown = "-";
  ::testing::internal::CaptureStdout();
  WriteReports(CertifiedCertificate(), paths);
  EXPECT_EQ(::testing::internal::GetCapturedStdout(), RenderMarkdown(CertifiedCertificate()));
}

}  // namespace
}  // namespace diffeocert::reports
