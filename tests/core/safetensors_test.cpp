// Malformed model files are rejected with the documented exit code and a
// one-line message naming the file and the tensor.
#include "src/safetensors.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "src/bilipnet.h"
#include "src/error.h"
#include "tests/core/test_support.h"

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
  auto [code, msg] = LoadError(WithHeader([](nlohmann::json& h) { h.erase("params.BiLipBlock.mon_0.fab1"); }));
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
  const auto params = BiLipNetParams::FromTensorFile(
      ReadSafetensors(testing::TestVector("tv_uneven.safetensors")), "tv_uneven");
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

TEST(SafetensorsTest, Sha256OfKnownString) {
  EXPECT_EQ(Sha256Hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
}

}  // namespace
}  // namespace diffeocert
