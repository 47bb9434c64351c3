// Malformed model files are rejected with the documented exit code and a
// one-line message naming the file and the tensor.
#include <diffeocert/src/safetensors.h>

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "tests/support/test_support.h"
#include <diffeocert/src/bilipnet.h>
#include <diffeocert/src/error.h>
#include <diffeocert/src/sha256.h>

namespace diffeocert {
namespace {

std::string Bytes() { return ReadFileToString(testing::TestVector("tv_small.safetensors")); }

// Returns the error's exit code and message for loading `bytes` as a model.
std::pair<ExitCode, std::string> LoadError(const std::string& bytes) {
  try {
    BiLipNetParams::FromTensorFile(ParseSafetensors(bytes, "model.safetensors"), "model.safetensors");
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos) << "message must be one line";
    return {e.code(), e.what()};
  }
  return {ExitCode::kSuccess, ""};
}

std::string WithHeader(const std::function<void(nlohmann::json&)>& edit) {
  const std::string bytes = Bytes();
  uint64_t n = 0;
  for (int i = 7; i >= 0; --i) n = (n << 8) | static_cast<unsigned char>(bytes[i]);
  nlohmann::json h = nlohmann::json::parse(bytes.substr(8, n));
  edit(h);
  TensorFile dummy;
  std::string text = h.dump();
  std::string out(8, '\0');
  for (int i = 0; i < 8; ++i) out[i] = static_cast<char>((text.size() >> (8 * i)) & 0xff);
  return out + text + bytes.substr(8 + n);
}

TEST(SafetensorsTest, TruncatedFile) {
  const std::string bytes = Bytes();
  auto [code, msg] = LoadError(bytes.substr(0, bytes.size() - 10));
  EXPECT_EQ(code, ExitCode::kDataError);

  EXPECT_NE(msg.find("model.safetensors"), std::string::npos) << msg;
  EXPECT_NE(msg.find("truncated"), std::string::npos) << msg;
  EXPECT_EQ(LoadError(bytes.substr(0, 5)).first, ExitCode::kDataError);
}

TEST(SafetensorsTest, GarbageHeader) {
  std::string bytes = Bytes();
  bytes[8] = '#';
  auto [code, msg] = LoadError(bytes);
  EXPECT_EQ(code, ExitCode::kDataError);
  EXPECT_NE(msg.find("not valid JSON"), std::string::npos) << msg;
}

TEST(SafetensorsTest, HeaderTooLarge) {
  std::string bytes = Bytes();
  for (int i = 0; i < 8; ++i) bytes[i] = static_cast<char>(0xff);
  auto [code, msg] = LoadError(bytes);
  EXPECT_EQ(code, ExitCode::kDataError);
  EXPECT_NE(msg.find("header too large"), std::string::npos) << msg;
}

TEST(SafetensorsTest, WrongShapeNamesTheTensor) {
  auto [code, msg] = LoadError(WithHeader([](nlohmann::json& h) {
    h["params.BiLipBlock.mon_1.Fq"]["shape"] = {4, 8};  // same byte count, wrong shape
  }));
  EXPECT_EQ(code, ExitCode::kDataError);
  EXPECT_NE(msg.find("params.BiLipBlock.mon_1.Fq"), std::string::npos) << msg;
  EXPECT_NE(msg.find("expected shape (2, 16)"), std::string::npos) << msg;
}

TEST(SafetensorsTest, MissingTensor) {
  TensorFile f = ReadSafetensors(testing::TestVector("tv_small.safetensors"));
  f.tensors.erase("params.BiLipBlock.mon_0.fab1");  // (erasing only the header entry would leave a gap)
  auto [code, msg] = LoadError(SerializeSafetensors(f, "F32"));
  EXPECT_EQ(code, ExitCode::kDataError);
  EXPECT_NE(msg.find("missing tensor mon_0.fab1"), std::string::npos) << msg;
}

TEST(SafetensorsTest, UnsupportedDtype) {
  auto [code, msg] = LoadError(WithHeader([](nlohmann::json& h) { h["params.BiLipBlock.uni_0.a"]["dtype"] = "I32"; }));
  EXPECT_EQ(code, ExitCode::kDataError);
  EXPECT_NE(msg.find("unsupported dtype I32"), std::string::npos) << msg;
  EXPECT_NE(msg.find("uni_0.a"), std::string::npos) << msg;
}

TEST(SafetensorsTest, NanWeightNamesTheTensorAndIndex) {
  TensorFile f = ReadSafetensors(testing::TestVector("tv_small.safetensors"));
  f.tensors["params.BiLipBlock.mon_0.Fab1"].values[5] = std::nan("");
  auto [code, msg] = LoadError(SerializeSafetensors(f, "F32"));
  EXPECT_EQ(code, ExitCode::kDataError);
  EXPECT_NE(msg.find("params.BiLipBlock.mon_0.Fab1"), std::string::npos) << msg;
  EXPECT_NE(msg.find("non-finite"), std::string::npos) << msg;
  EXPECT_NE(msg.find("index 5"), std::string::npos) << msg;
}

TEST(SafetensorsTest, LognuWithoutTauMetadata) {
  TensorFile f = ReadSafetensors(testing::TestVector("tv_lognu.safetensors"));
  f.metadata.erase("tau");
  try {
    BiLipNetParams::FromTensorFile(f, "m.safetensors");
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ExitCode::kDataError);
    EXPECT_NE(std::string(e.what()).find("tau"), std::string::npos);
  }
}

TEST(SafetensorsTest, MissingFile) {
  try {
    ReadSafetensors("/nonexistent/model.safetensors");
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ExitCode::kNoInput);
    EXPECT_NE(std::string(e.what()).find("/nonexistent/model.safetensors"), std::string::npos);
  }
}

TEST(SafetensorsTest, RoundTripInF64AndF32KeepsTheModel) {
  const auto params =
      BiLipNetParams::FromTensorFile(ReadSafetensors(testing::TestVector("tv_uneven.safetensors")), "tv_uneven");
  for (const char* dtype : {"F32", "F64"}) {
    const std::string bytes = SerializeSafetensors(params.ToTensorFile(), dtype);
    const auto back = BiLipNetParams::FromTensorFile(ParseSafetensors(bytes, "rt"), "rt");
    BiLipNet a(params), b(back);
    const PointBatch x = PointBatch::Random(2, 20);
    PointBatch ya, yb;
    a.Evaluate(x, &ya);
    b.Evaluate(x, &yb);
    EXPECT_EQ(ya, yb) << dtype;  // the parameters are float32 values: both dtypes hold them exactly
  }
}

// A file from raw header text and data bytes.
std::string RawFile(const std::string& header, const std::string& data) {
  std::string out(8, '\0');
  for (int i = 0; i < 8; ++i) out[i] = static_cast<char>((header.size() >> (8 * i)) & 0xff);
  return out + header + data;
}

TEST(SafetensorsTest, DuplicateNamesAreRejected) {
  // A plain JSON parse keeps the second entry: the certified radius changed silently.
  const std::string h = R"({"w": {"dtype": "F32", "shape": [1], "data_offsets": [0, 4]},)"
                        R"( "w": {"dtype": "F32", "shape": [1], "data_offsets": [4, 8]}})";
  testing::ExpectError([&] { ParseSafetensors(RawFile(h, std::string(8, '\0')), "m.safetensors"); },
                       ExitCode::kDataError, {"m.safetensors", "\"w\" twice"});
  const std::string m =
      R"({"__metadata__": {"tau": "2", "tau": "50"}, "w": {"dtype": "F32", "shape": [1], "data_offsets": [0, 4]}})";
  testing::ExpectError([&] { ParseSafetensors(RawFile(m, std::string(4, '\0')), "m.safetensors"); },
                       ExitCode::kDataError, {"\"tau\" twice"});
}

TEST(SafetensorsTest, OffsetsMustTileTheDataExactly) {
  const std::string four(4, '\0'), eight(8, '\0'), twelve(12, '\0');
  auto entry = [](const char* name, int b, int e) {
    return "\"" + std::string(name) + "\": {\"dtype\": \"F32\", \"shape\": [" + std::to_string((e - b) / 4) +
           "], \"data_offsets\": [" + std::to_string(b) + ", " + std::to_string(e) + "]}";
  };
  // Overlap.
  testing::ExpectError(
      [&] { ParseSafetensors(RawFile("{" + entry("a", 0, 8) + ", " + entry("b", 4, 8) + "}", eight), "m"); },
      ExitCode::kDataError, {"overlap"});
  // Gap.
  testing::ExpectError(
      [&] { ParseSafetensors(RawFile("{" + entry("a", 0, 4) + ", " + entry("b", 8, 12) + "}", twelve), "m"); },
      ExitCode::kDataError, {"tensor b", "gap of 4 bytes"});
  // Trailing bytes.
  testing::ExpectError([&] { ParseSafetensors(RawFile("{" + entry("a", 0, 4) + "}", eight), "m"); },
                       ExitCode::kDataError, {"4 trailing bytes"});
  // End before begin.
  testing::ExpectError(
      [&] { ParseSafetensors(RawFile(R"({"a": {"dtype": "F32", "shape": [0], "data_offsets": [4, 0]}})", four), "m"); },
      ExitCode::kDataError, {"end before they begin"});
  // Out of order in the header is fine: the data is what must tile.
  const TensorFile ok = ParseSafetensors(RawFile("{" + entry("z", 0, 4) + ", " + entry("a", 4, 8) + "}", eight), "m");
  EXPECT_EQ(ok.tensors.size(), 2u);
  // Deep nesting is refused before it costs anything.
  testing::ExpectError([&] { ParseSafetensors(RawFile(std::string(10000, '[') + std::string(10000, ']'), ""), "m"); },
                       ExitCode::kDataError, {"nested deeper"});
}

TEST(SafetensorsTest, GenuineFloat64WeightsLoad) {
  TensorFile f = ReadSafetensors(testing::TestVector("tv_small.safetensors"));
  for (auto& [name, t] : f.tensors)
    for (double& v : t.values) v *= 1 + 1e-10;  // no longer float32 values
  const auto params = BiLipNetParams::FromTensorFile(ParseSafetensors(SerializeSafetensors(f, "F64"), "f64"), "f64");
  EXPECT_NE(static_cast<double>(static_cast<float>(params.uni[0].W(0, 0))), params.uni[0].W(0, 0));
}

TEST(SafetensorsTest, CayleyMatricesMustHaveANorm) {
  TensorFile f = ReadSafetensors(testing::TestVector("tv_small.safetensors"));
  for (double& v : f.tensors["params.BiLipBlock.mon_0.Fq"].values) v = 0;
  auto [code, msg] = LoadError(SerializeSafetensors(f, "F32"));
  EXPECT_EQ(code, ExitCode::kDataError);
  EXPECT_NE(msg.find("params.BiLipBlock.mon_0.Fq"), std::string::npos) << msg;
  EXPECT_NE(msg.find("all-zero"), std::string::npos) << msg;
  f = ReadSafetensors(testing::TestVector("tv_small.safetensors"));
  f.tensors["params.BiLipBlock.uni_1.W"].values[0] = 1e200;  // F64 only: its square overflows
  std::tie(code, msg) = LoadError(SerializeSafetensors(f, "F64"));
  EXPECT_EQ(code, ExitCode::kDataError);
  EXPECT_NE(msg.find("params.BiLipBlock.uni_1.W"), std::string::npos) << msg;
  EXPECT_NE(msg.find("1e+200"), std::string::npos) << msg;
}

TEST(SafetensorsTest, HashIsTheFilesHash) {
  const std::string path = testing::TestVector("tv_small.safetensors");
  EXPECT_EQ(ReadSafetensors(path).sha256, Sha256Hex(ReadFileToString(path)));
  EXPECT_EQ(ParseSafetensors(ReadFileToString(path), "x").sha256, Sha256Hex(ReadFileToString(path)));
}

}  // namespace
}  // namespace diffeocert
