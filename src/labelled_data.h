// Labelled point sets for training and evaluating a learned planner: points in
// world coordinates, a safe/unsafe label and the cost-to-go of safe points.
//
// Two file formats are read:
//  - CSV  "x,y,label[,cost]", optionally after one header line of column
//    names (x,y,label,cost); label 0 or "safe" = safe, 1 or "unsafe" = unsafe
//    (words in any case); a missing, empty, "inf" or "nan" cost means "no cost".
//  - MATLAB v5 .mat in the layout the paper's code publishes
//    (map_10000_barrier_value.mat): row vectors x_1, x_2 (world metres),
//    y_1 (cost-to-go, inf on boundary points) and labels (0 = RRT node inside
//    the safe set, 1..4 = boundary sample; the number says which way the wall
//    faces). Any numeric MATLAB class is accepted for every variable; other
//    numeric variables may be present, cells, structs and objects may not,
//    and every declared size is checked before libmatio reads the file
//    (src/mat_v5_index.h). MATLAB's -v6 and -v7 files; not -v7.3 (HDF5) or v4.
// Bad input throws Error(kDataError) with one line naming the file and the
// variable or line; a missing file throws Error(kNoInput).
#pragma once

#include <Eigen/Core>
#include <string>

namespace diffeocert {

struct LabelledData {
  static constexpr int kSafe = 0;
  static constexpr int kUnsafe = 1;

  Eigen::Matrix2Xd points;    // world coordinates, one point per column
  Eigen::VectorXi label;      // kSafe or kUnsafe
  Eigen::VectorXd cost;       // cost-to-go (metres) of safe points; NaN or inf if unknown / unsafe
  Eigen::VectorXi raw_label;  // the file's own label (the .mat's 0..4; CSV: == label)
  std::string source;         // file path or generator description, for messages
  std::string sha256;         // of the file read (empty for generated data)

  int size() const { return static_cast<int>(points.cols()); }
  int CountSafe() const;
  int CountUnsafe() const { return size() - CountSafe(); }
  // Number of safe points whose cost is finite.
  int CountFiniteCost() const;

  // Appends `other` (sources are joined with " + ").
  void Append(const LabelledData& other);
  // Throws std::invalid_argument if the members disagree in length or a label
  // is not 0/1 (a programming error, not bad user data).
  void CheckConsistent() const;
};

// Readers. `path` is used verbatim in error messages.
LabelledData ReadLabelledCsv(const std::string& path);
LabelledData ParseLabelledCsv(const std::string& text, const std::string& source);
LabelledData ReadLabelledMat(const std::string& path);
// By extension: ".mat" -> ReadLabelledMat, anything else -> ReadLabelledCsv.
LabelledData ReadLabelledData(const std::string& path);

// Writes "x,y,label,cost" with a header line and 17 significant digits
// (atomically); non-finite costs are written as "inf".
void WriteLabelledCsv(const std::string& path, const LabelledData& data);

}  // namespace diffeocert
