// Readers of labelled point sets: the reference's MATLAB file and CSV.
#include <diffeocert/src/labelled_data.h>

#include <gtest/gtest.h>
#include <matio.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "tests/train/train_test_support.h"
#include <diffeocert/src/error.h>

namespace diffeocert {
namespace {

using train_testing::TestVector;

std::string TempPath(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("diffeocert_train_" + std::to_string(::getpid()) + "_" + name))
      .string();
}

using ::diffeocert::testing::ExpectError;

TEST(LabelledDataTest, ReadsTheReferenceCorridorMat) {
  const LabelledData d = ReadLabelledMat(TestVector("reference_corridor_dataset.mat"));
  ASSERT_EQ(d.size(), 10000);
  EXPECT_EQ(d.CountSafe(), 5000);
  EXPECT_EQ(d.CountUnsafe(), 5000);
  EXPECT_EQ(d.CountFiniteCost(), 5000);
  int raw_counts[5] = {0, 0, 0, 0, 0};
  double cmin = INFINITY, cmax = -INFINITY;
  for (int i = 0; i < d.size(); ++i) {
    ASSERT_GE(d.raw_label[i], 0);
    ASSERT_LE(d.raw_label[i], 4);
    ++raw_counts[d.raw_label[i]];
    EXPECT_EQ(d.label[i], d.raw_label[i] == 0 ? LabelledData::kSafe : LabelledData::kUnsafe);
    // World metres inside the [-8, 8]^2 box.
    EXPECT_LE(d.points.col(i).cwiseAbs().maxCoeff(), 8.0 + 1e-12);
    if (d.label[i] == LabelledData::kSafe) {
      ASSERT_TRUE(std::isfinite(d.cost[i]));
      cmin = std::min(cmin, d.cost[i]);
      cmax = std::max(cmax, d.cost[i]);
    } else {
      EXPECT_TRUE(std::isinf(d.cost[i]));
    }
  }
  EXPECT_EQ(raw_counts[0], 5000);
  EXPECT_EQ(raw_counts[1] + raw_counts[2] + raw_counts[3] + raw_counts[4], 5000);
  for (int k = 1; k <= 4; ++k) EXPECT_GT(raw_counts[k], 0);
  // Cost-to-go in metres from the root near (0, 7): at most a few tens of metres.
  EXPECT_GE(cmin, 0.0);
  EXPECT_LT(cmin, 0.5);
  EXPECT_GT(cmax, 15.0);
  EXPECT_LT(cmax, 40.0);
  EXPECT_EQ(ReadLabelledData(TestVector("reference_corridor_dataset.mat")).size(), 10000);
}

// The convention (0 = safe) also in words, and only a header of column names is skipped.
TEST(LabelledDataTest, CsvLabelsAcceptWordsAndTheHeaderMustBeNames) {
  const LabelledData d = ParseLabelledCsv("x,y,label,cost\n0,1,safe,2\n1,2,UNSAFE\n3,4,0\n5,6,1,\n", "f.csv");
  ASSERT_EQ(d.size(), 4);
  EXPECT_EQ(d.label[0], LabelledData::kSafe);
  EXPECT_EQ(d.label[1], LabelledData::kUnsafe);
  EXPECT_EQ(d.label[2], LabelledData::kSafe);
  EXPECT_EQ(d.label[3], LabelledData::kUnsafe);
  EXPECT_EQ(d.cost[0], 2.0);
  ExpectError([] { ParseLabelledCsv("1,2,maybe\n", "f.csv"); }, ExitCode::kDataError,
              {"f.csv", "line 1", "0 or safe, 1 or unsafe", "maybe"});
  // Before: any first line whose x was not a number was skipped as a header.
  ExpectError([] { ParseLabelledCsv("0.5 0.8,1,0\n1,2,0\n", "f.csv"); }, ExitCode::kDataError, {"line 1"});
  EXPECT_EQ(ParseLabelledCsv("4e-320,1,0\n", "f.csv").points(0, 0), 4e-320);  // subnormals are numbers
}

TEST(LabelledDataTest, MatErrorsNameFileAndVariable) {
  ExpectError([] { ReadLabelledMat("/nonexistent/x.mat"); }, ExitCode::kNoInput, {"/nonexistent/x.mat"});
  const std::string junk = TempPath("junk.mat");
  {
    std::ofstream(junk) << "not a mat file at all, just some text padding padding padding "
                           "padding padding padding padding padding padding padding padding";
  }
  ExpectError([&] { ReadLabelledMat(junk); }, ExitCode::kDataError, {junk});
  std::remove(junk.c_str());
}

// Writes a v5 .mat with the given row vectors (doubles).
void WriteMat(const std::string& path, const std::vector<std::pair<std::string, std::vector<double>>>& vars) {
  mat_t* mat = Mat_CreateVer(path.c_str(), nullptr, MAT_FT_MAT5);
  ASSERT_NE(mat, nullptr);
  for (const auto& [name, values] : vars) {
    size_t dims[2] = {1, values.size()};
    matvar_t* v =
        Mat_VarCreate(name.c_str(), MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dims, const_cast<double*>(values.data()), 0);
    ASSERT_NE(v, nullptr);
    ASSERT_EQ(Mat_VarWrite(mat, v, MAT_COMPRESSION_NONE), 0);
    Mat_VarFree(v);
  }
  Mat_Close(mat);
}

TEST(LabelledDataTest, MatLayoutErrors) {
  const std::string path = TempPath("bad.mat");
  const std::vector<double> x = {0, 1, 2}, c = {0.5, INFINITY, 1.0}, l = {0, 1, 0};
  WriteMat(path, {{"x_1", x}, {"x_2", x}, {"labels", l}});
  ExpectError([&] { ReadLabelledMat(path); }, ExitCode::kDataError, {path, "y_1", "missing"});
  WriteMat(path, {{"x_1", x}, {"x_2", {0, 1}}, {"y_1", c}, {"labels", l}});
  ExpectError([&] { ReadLabelledMat(path); }, ExitCode::kDataError, {path, "x_2", "2 entries"});
  WriteMat(path, {{"x_1", {0, NAN, 2}}, {"x_2", x}, {"y_1", c}, {"labels", l}});
  ExpectError([&] { ReadLabelledMat(path); }, ExitCode::kDataError, {path, "x_1", "index 1"});
  WriteMat(path, {{"x_1", x}, {"x_2", x}, {"y_1", {INFINITY, 1, 1}}, {"labels", l}});
  ExpectError([&] { ReadLabelledMat(path); }, ExitCode::kDataError, {path, "y_1", "index 0"});
  WriteMat(path, {{"x_1", x}, {"x_2", x}, {"y_1", c}, {"labels", {0, 9, 0}}});
  ExpectError([&] { ReadLabelledMat(path); }, ExitCode::kDataError, {path, "labels", "index 1"});
  WriteMat(path, {{"x_1", x}, {"x_2", x}, {"y_1", c}, {"labels", l}});
  const LabelledData ok = ReadLabelledMat(path);
  EXPECT_EQ(ok.size(), 3);
  EXPECT_EQ(ok.CountSafe(), 2);
  std::remove(path.c_str());
}

TEST(LabelledDataTest, CsvWithAndWithoutHeaderAndCost) {
  const LabelledData a = ParseLabelledCsv("x,y,label,cost\n1,2,0,3.5\n-1,0.5,1,inf\n", "a.csv");
  ASSERT_EQ(a.size(), 2);
  EXPECT_EQ(a.points(0, 0), 1);
  EXPECT_EQ(a.points(1, 1), 0.5);
  EXPECT_EQ(a.label[0], LabelledData::kSafe);
  EXPECT_EQ(a.label[1], LabelledData::kUnsafe);
  EXPECT_EQ(a.cost[0], 3.5);
  EXPECT_TRUE(std::isinf(a.cost[1]));

  const LabelledData b = ParseLabelledCsv("0,0,0\n1,1,1\r\n\n# comment\n2,2,0,\n", "b.csv");
  ASSERT_EQ(b.size(), 3);
  EXPECT_TRUE(std::isnan(b.cost[0]));
  EXPECT_TRUE(std::isnan(b.cost[2]));
  EXPECT_EQ(b.CountFiniteCost(), 0);
}

TEST(LabelledDataTest, CsvErrorsNameFileAndLine) {
  ExpectError([] { ParseLabelledCsv("x,y,label\n1,2,0\n3,nan,1\n", "f.csv"); }, ExitCode::kDataError,
              {"f.csv", "line 3", "finite"});
  ExpectError([] { ParseLabelledCsv("1,2,7\n", "f.csv"); }, ExitCode::kDataError, {"f.csv", "line 1", "label"});
  ExpectError([] { ParseLabelledCsv("1,2\n", "f.csv"); }, ExitCode::kDataError, {"f.csv", "line 1"});
  ExpectError([] { ParseLabelledCsv("1,2,0,abc\n", "f.csv"); }, ExitCode::kDataError, {"f.csv", "line 1", "cost"});
  ExpectError([] { ParseLabelledCsv("x,y,label\n", "f.csv"); }, ExitCode::kDataError, {"f.csv"});
  ExpectError([] { ParseLabelledCsv("1,2,0\nx,y,label\n", "f.csv"); }, ExitCode::kDataError, {"f.csv", "line 2"});
  ExpectError([] { ReadLabelledCsv("/nonexistent/f.csv"); }, ExitCode::kNoInput, {"/nonexistent/f.csv"});
}

TEST(LabelledDataTest, CsvRoundTripAndAppend) {
  LabelledData d = ParseLabelledCsv("0.1,0.2,0,1.25\n0.3,0.4,1\n", "a");
  const std::string path = TempPath("roundtrip.csv");
  WriteLabelledCsv(path, d);
  const LabelledData e = ReadLabelledCsv(path);
  EXPECT_EQ(e.points, d.points);
  EXPECT_EQ(e.label, d.label);
  EXPECT_EQ(e.cost[0], 1.25);
  EXPECT_TRUE(std::isinf(e.cost[1]));
  std::remove(path.c_str());
  d.Append(e);
  EXPECT_EQ(d.size(), 4);
  EXPECT_EQ(d.CountSafe(), 2);
}

}  // namespace
}  // namespace diffeocert
