// `report` as a job (api/report_job.h): the committed certificate of the
// shipped model rendered again, the exit code following its verdict, and
// what ResolveReport refuses.
#include <diffeocert/api/report_job.h>

#include <gtest/gtest.h>

#include <fstream>

#include "tests/support/test_support.h"
#include <diffeocert/reports/markdown_report.h>
#include <diffeocert/src/error.h>
#include <diffeocert/src/file_io.h>

namespace diffeocert::api {
namespace {

const std::string kCertificate = testing::SourceDir() + "/examples/corridor.certificate.json";

TEST(ReportJob, RendersTheCertificateAndExitsByItsVerdict) {
  ReportJob job;
  job.certificate = kCertificate;
  job.paths.markdown = testing::TempDir() + "/summary.md";
  job.paths.junit = testing::TempDir() + "/junit.xml";
  const nlohmann::json cert = ResolveReport(job);
  EXPECT_EQ(cert.at("verdict"), "certified");
  EXPECT_EQ(RunReportJob(job), 0);
  const std::string md = ReadFileToString(job.paths.markdown);
  EXPECT_EQ(md, reports::RenderMarkdown(cert));
  EXPECT_NE(md.find("CERTIFIED"), std::string::npos) << md.substr(0, 400);
  EXPECT_NE(ReadFileToString(job.paths.junit).find("<testsuite"), std::string::npos);

  nlohmann::json violated = cert;
  violated["verdict"] = "violated";
  EXPECT_EQ(FinishReport(violated), 1);
  violated["verdict"] = "inconclusive";
  EXPECT_EQ(FinishReport(violated), 2);
  EXPECT_EQ(FinishReport(nlohmann::json::array()), 2);
}

TEST(ReportJob, Refusals) {
  ReportJob job;
  job.certificate = kCertificate;
  std::string why;
  EXPECT_FALSE(job.IsValid(&why));
  EXPECT_EQ(why, "report: give at least one of --html, --junit, --markdown, --figures");
  EXPECT_DC_ERROR(ResolveReport(job), ExitCode::kUsage, "report: give at least one of");
  job.paths.html = testing::TempDir() + "/r.html";
  EXPECT_TRUE(job.IsValid(&why));
  job.certificate = testing::TempDir() + "/not.json";
  std::ofstream(job.certificate) << "{\"verdict\": ";
  EXPECT_DC_ERROR(ResolveReport(job), ExitCode::kDataError, "not.json: not valid JSON");
  job.certificate = "/nonexistent/c.json";
  EXPECT_DC_ERROR(ResolveReport(job), ExitCode::kNoInput, "/nonexistent/c.json");
}

}  // namespace
}  // namespace diffeocert::api
