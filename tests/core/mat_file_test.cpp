// MATLAB v5 files are checked before libmatio reads them (src/mat_v5_index.h):
// every declared size must fit in the bytes that hold it. The files here are
// written byte by byte from the MAT-file format's layout (tag, array flags,
// dimensions, name, data), in both byte orders and compressed, so that each
// declared size can be made to lie.
#include <gtest/gtest.h>
#include <zlib.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <vector>

#include "tests/support/test_support.h"
#include <diffeocert/src/error.h>
#include <diffeocert/src/file_io.h>
#include <diffeocert/src/labelled_data.h>
#include <diffeocert/src/mat_v5_index.h>

namespace diffeocert {
namespace {

using testing::ExpectError;

constexpr uint32_t kMiInt8 = 1, kMiUint8 = 2, kMiInt32 = 5, kMiUint32 = 6, kMiDouble = 9, kMiMatrix = 14,
                   kMiCompressed = 15;
constexpr uint32_t kClassCell = 1, kClassStruct = 2, kClassDouble = 6;

class MatWriter {
 public:
  explicit MatWriter(bool big_endian = false) : big_(big_endian) {}

  std::string U32(uint32_t v) const {
    std::string s(4, '\0');
    for (int i = 0; i < 4; ++i) s[big_ ? 3 - i : i] = static_cast<char>((v >> (8 * i)) & 0xff);
    return s;
  }
  std::string Doubles(const std::vector<double>& xs) const {
    std::string s;
    for (double x : xs) {
      uint64_t u;
      std::memcpy(&u, &x, 8);
      std::string b(8, '\0');
      for (int i = 0; i < 8; ++i) b[big_ ? 7 - i : i] = static_cast<char>((u >> (8 * i)) & 0xff);
      s += b;
    }
    return s;
  }
  // Tag, data, padding to 8 bytes.
  std::string Element(uint32_t type, const std::string& data, uint32_t declared = UINT32_MAX) const {
    std::string s = U32(type) + U32(declared == UINT32_MAX ? static_cast<uint32_t>(data.size()) : declared) + data;
    s.resize((s.size() + 7) / 8 * 8, '\0');
    return s;
  }
  // The contents of an miMATRIX element: flags, dims, name, then `rest` (data elements).
  std::string ArrayBody(uint32_t class_id, const std::vector<uint32_t>& dims, const std::string& name,
                        const std::string& rest) const {
    std::string d;
    for (uint32_t n : dims) d += U32(n);
    return Element(kMiUint32, U32(class_id) + U32(0)) + Element(kMiInt32, d) + Element(kMiInt8, name) + rest;
  }
  std::string Array(uint32_t class_id, const std::vector<uint32_t>& dims, const std::string& name,
                    const std::string& rest) const {
    return Element(kMiMatrix, ArrayBody(class_id, dims, name, rest));
  }
  std::string DoubleRow(const std::string& name, const std::vector<double>& xs) const {
    return Array(kClassDouble, {1, static_cast<uint32_t>(xs.size())}, name, Element(kMiDouble, Doubles(xs)));
  }
  std::string Compressed(const std::string& element) const {
    uLongf n = compressBound(element.size());
    std::string out(n, '\0');
    EXPECT_EQ(
        compress(reinterpret_cast<Bytef*>(&out[0]), &n, reinterpret_cast<const Bytef*>(element.data()), element.size()),
        Z_OK);
    out.resize(n);
    return U32(kMiCompressed) + U32(static_cast<uint32_t>(n)) + out;  // no padding after compressed data
  }
  std::string File(const std::string& elements, uint16_t version = 0x0100) const {
    std::string h = "MATLAB 5.0 MAT-file, written by diffeocert's tests";
    h.resize(124, ' ');
    const char v[2] = {static_cast<char>(version & 0xff), static_cast<char>(version >> 8)};
    h += big_ ? std::string{v[1], v[0]} : std::string{v[0], v[1]};
    h += big_ ? "MI" : "IM";
    return h + elements;
  }
  // x_1, x_2, y_1, labels of three points.
  std::string Good() const {
    return DoubleRow("x_1", {0, 1, 2}) + DoubleRow("x_2", {3, 4, 5}) + DoubleRow("y_1", {1, 0.5, 0}) +
           DoubleRow("labels", {0, 0, 1});
  }

 private:
  bool big_;
};

std::string Save(const std::string& name, const std::string& bytes) {
  const std::string path = testing::TempDir() + "/" + name;
  std::ofstream(path, std::ios::binary) << bytes;
  return path;
}

// The fuzzer's finding: x_1's name tag declares 2788656213 bytes (libmatio
// asked for 2.8 GB before reading them); the file has 326.
TEST(MatFileTest, FuzzerFindingIsRefusedBeforeLibmatioAllocates) {
  const std::string path = testing::SourceDir() + "/fuzz/corpus/labelled_mat_fuzzer/finding-name-length-2.8GB.mat";
  const std::string bytes = ReadFileToString(path);
  ASSERT_EQ(bytes.size(), 326u);
  ExpectError([&] { IndexMatV5(bytes, path); }, ExitCode::kDataError,
              {path, "the array at byte 128", "2788656213-byte name"});
  ExpectError([&] { ReadLabelledMat(path); }, ExitCode::kDataError, {path, "2788656213-byte name"});
}

TEST(MatFileTest, IndexesTheReferenceCorridorFile) {
  const std::string path = testing::TestVector("reference_corridor_dataset.mat");
  const std::vector<MatVariable> vars = IndexMatV5(ReadFileToString(path), path);
  ASSERT_EQ(vars.size(), 5u);
  const char* names[] = {"x_1", "x_2", "y_1", "y_2", "labels"};
  for (size_t i = 0; i < 5; ++i) {
    EXPECT_EQ(vars[i].name, names[i]);
    EXPECT_EQ(vars[i].class_id, i < 4 ? MatVariable::kDouble : 14);  // labels: int64
    EXPECT_EQ(vars[i].dims, (std::vector<uint32_t>{1, 10000}));
    EXPECT_EQ(vars[i].elements, 10000u);
    EXPECT_FALSE(vars[i].compressed);
  }
  EXPECT_EQ(vars[0].offset, 128u);
  EXPECT_EQ(vars[4].offset, 320352u);  // 128 + 4 x (8 + 80048): header, tag, flags, dims, name, 10000 doubles
}

TEST(MatFileTest, ReadsBothByteOrdersAndCompressedVariables) {
  for (bool big : {false, true}) {
    const MatWriter w(big);
    for (bool compress : {false, true}) {
      SCOPED_TRACE(std::string(big ? "big" : "little") + "-endian, " + (compress ? "compressed" : "plain"));
      const std::string body =
          compress ? w.Compressed(w.DoubleRow("x_1", {0, 1, 2})) + w.Compressed(w.DoubleRow("x_2", {3, 4, 5})) +
                         w.DoubleRow("y_1", {1, 0.5, 0}) + w.Compressed(w.DoubleRow("labels", {0, 0, 1}))
                   : w.Good();
      const LabelledData d = ReadLabelledMat(Save("good.mat", w.File(body)));
      ASSERT_EQ(d.size(), 3);
      EXPECT_EQ(d.points(0, 2), 2.0);
      EXPECT_EQ(d.points(1, 1), 4.0);
      EXPECT_EQ(d.cost[1], 0.5);
      EXPECT_EQ(d.label[2], LabelledData::kUnsafe);
      EXPECT_EQ(d.CountSafe(), 2);
    }
  }
}

TEST(MatFileTest, DeclaredSizesBeyondTheirBytesAreRefused) {
  const MatWriter w;
  // Element count: 65535 x 65535 doubles declared, 3 given (libmatio would allocate 34 GB).
  const std::string huge = w.Array(kClassDouble, {65535, 65535}, "x_1", w.Element(kMiDouble, w.Doubles({0, 1, 2})));
  ExpectError([&] { ReadLabelledMat(Save("huge.mat", w.File(huge + w.Good()))); }, ExitCode::kDataError,
              {"huge.mat", "variable x_1 (at byte 128)", "declares 4294836225 elements", "24 bytes"});
  // The same inside a compressed variable: checked against the inflated bytes.
  ExpectError([&] { ReadLabelledMat(Save("huge_z.mat", w.File(w.Compressed(huge) + w.Good()))); }, ExitCode::kDataError,
              {"huge_z.mat", "variable x_1", "declares 4294836225 elements"});
  // A data element that declares more bytes than the array has.
  const std::string lying =
      w.Array(kClassDouble, {1, 3}, "x_2", w.U32(kMiDouble) + w.U32(1u << 30) + w.Doubles({0, 1, 2}));
  ExpectError([&] { ReadLabelledMat(Save("lying.mat", w.File(lying))); }, ExitCode::kDataError,
              {"lying.mat", "variable x_2", "the data declares 1073741824 bytes"});
  // An array that declares more bytes than the file has after its tag (cut short).
  const std::string file = w.File(w.Good());
  const std::string cut = file.substr(0, file.size() - 20);
  ExpectError([&] { ReadLabelledMat(Save("cut.mat", cut)); }, ExitCode::kDataError,
              {"cut.mat", "the array at byte", "declares 80 bytes, the file has 60 after it"});
  // A compressed array cut short: its stream ends inside the data.
  std::vector<double> values(200);
  for (size_t i = 0; i < values.size(); ++i) values[i] = std::sqrt(static_cast<double>(i) + 0.5);
  std::string z = w.Compressed(w.DoubleRow("x_1", values));
  z = z.substr(0, z.size() - 100);
  const std::string zcut = z.substr(0, 4) + w.U32(static_cast<uint32_t>(z.size() - 8)) + z.substr(8);
  ExpectError([&] { ReadLabelledMat(Save("zcut.mat", w.File(zcut))); }, ExitCode::kDataError,
              {"zcut.mat", "variable x_1", "its bytes end inside the data"});
  // A rank that no MATLAB array has.
  const std::string ranky = w.Array(kClassDouble, std::vector<uint32_t>(2000, 1), "x_1", w.Element(kMiDouble, ""));
  ExpectError([&] { ReadLabelledMat(Save("rank.mat", w.File(ranky))); }, ExitCode::kDataError,
              {"rank.mat", "declares 2000 dimensions"});
}

TEST(MatFileTest, OnlyNumericArraysAreRead) {
  const MatWriter w;
  // A struct and a cell (libmatio reads their fields and cells recursively, allocating what they declare).
  const std::string meta = w.Array(kClassStruct, {1, 1}, "meta", w.Element(kMiInt32, w.U32(4)));
  ExpectError([&] { ReadLabelledMat(Save("struct.mat", w.File(w.Good() + meta))); }, ExitCode::kDataError,
              {"struct.mat", "variable meta", "is a struct", "numeric arrays only"});
  const std::string cells = w.Array(kClassCell, {1, 2}, "notes", "");
  ExpectError([&] { ReadLabelledMat(Save("cell.mat", w.File(cells + w.Good()))); }, ExitCode::kDataError,
              {"cell.mat", "variable notes", "is a cell array"});
  // Extra numeric variables are fine; a duplicated one is ambiguous.
  const std::string extra = w.Array(kClassDouble, {2, 2}, "extra", w.Element(kMiUint8, std::string(4, '\1')));
  EXPECT_EQ(ReadLabelledMat(Save("extra.mat", w.File(extra + w.Good()))).size(), 3);
  ExpectError(
      [&] {
        ReadLabelledMat(Save("dup.mat", w.File(w.Good() + w.DoubleRow("x_2", {9, 9, 9}))));
      },
      ExitCode::kDataError, {"dup.mat", "variable x_2 appears 2 times"});
  // A target that is a matrix is refused before libmatio reads its data.
  const std::string matrix = w.Array(kClassDouble, {2, 2}, "y_1", w.Element(kMiDouble, w.Doubles({1, 2, 3, 4})));
  ExpectError([&] { ReadLabelledMat(Save("matrix.mat", w.File(matrix + w.Good()))); }, ExitCode::kDataError,
              {"matrix.mat", "variable y_1 appears 2 times"});
  ExpectError(
      [&] {
        ReadLabelledMat(Save("matrix2.mat", w.File(w.DoubleRow("x_1", {0, 1, 2}) + w.DoubleRow("x_2", {3, 4, 5}) +
                                                   matrix + w.DoubleRow("labels", {0, 0, 1}))));
      },
      ExitCode::kDataError, {"matrix2.mat", "variable y_1 must be a row or column vector"});
}

// A name is any bytes; a message stays one line (the fuzzer found "labe\no").
TEST(MatFileTest, NamesInMessagesArePrintable) {
  const MatWriter w;
  const std::string odd = w.Array(kClassStruct, {1, 1}, "labe\nl\x01s", "");
  const std::string message = ExpectError([&] { ReadLabelledMat(Save("odd.mat", w.File(odd + w.Good()))); },
                                          ExitCode::kDataError, {"odd.mat", "variable labe\\x0al\\x01s (at byte 128)"});
  EXPECT_EQ(message.find('\n'), std::string::npos);
  const std::string finding = testing::SourceDir() + "/fuzz/corpus/labelled_mat_fuzzer/finding-newline-in-name.mat";
  EXPECT_EQ(ExpectError([&] { ReadLabelledMat(finding); }, ExitCode::kDataError, {finding}).find('\n'),
            std::string::npos);
}

TEST(MatFileTest, OtherFormatsAreNamed) {
  const MatWriter w;
  ExpectError([&] { ReadLabelledMat(Save("v73.mat", w.File("", 0x0200))); }, ExitCode::kDataError,
              {"v73.mat", "v7.3 (HDF5)", "-v7"});
  ExpectError([&] { ReadLabelledMat(Save("short.mat", "MATLAB 5.0")); }, ExitCode::kDataError,
              {"short.mat", "128-byte header"});
  std::string v4 = w.File(w.Good());
  v4[126] = 'x';
  ExpectError([&] { ReadLabelledMat(Save("v4.mat", v4)); }, ExitCode::kDataError, {"v4.mat", "endian indicator"});
  ExpectError([&] { ReadLabelledMat(Save("junk.mat", w.File(w.Good() + "1234567"))); }, ExitCode::kDataError,
              {"junk.mat", "truncated tag (7 bytes)"});
  ExpectError([&] { ReadLabelledMat(Save("type.mat", w.File(w.Element(kMiDouble, w.Doubles({1})) + w.Good()))); },
              ExitCode::kDataError, {"type.mat", "the array at byte 128", "element type 9 is not an array"});
}

}  // namespace
}  // namespace diffeocert
