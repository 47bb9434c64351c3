// Bad input never crashes: random truncations and byte flips of a valid model,
// and random edits of valid polygon / points text, either load or raise a
// diffeocert::Error with a data / no-input code and a one-line message.
#include <gtest/gtest.h>

#include <random>

#include "tests/support/test_support.h"
#include <diffeocert/src/bilipnet.h>
#include <diffeocert/src/error.h>
#include <diffeocert/src/points_io.h>
#include <diffeocert/src/safetensors.h>

namespace diffeocert {
namespace {

template <typename F>
void ExpectLoadsOrDataError(F&& load, const std::string& what) {
  try {
    load();
  } catch (const Error& e) {
    EXPECT_TRUE(e.code() == ExitCode::kDataError || e.code() == ExitCode::kNoInput) << what << ": " << e.what();
    EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos) << what;
  } catch (const std::exception& e) {
    ADD_FAILURE() << what << ": unexpected exception " << e.what();
  }
}

TEST(FuzzInputsTest, CorruptedSafetensorsNeverCrash) {
  const std::string good = ReadFileToString(testing::TestVector("tv_uneven.safetensors"));
  std::mt19937_64 rng(11);
  for (int trial = 0; trial < 400; ++trial) {
    std::string bytes = good;
    const int kind = trial % 3;
    if (kind == 0) {
      bytes.resize(std::uniform_int_distribution<size_t>(0, good.size() - 1)(rng));
    } else {
      // Flip a few bytes, mostly in the header where structure lives.
      const size_t header = 8 + (static_cast<unsigned char>(good[0]) | (static_cast<unsigned char>(good[1]) << 8));
      for (int f = 0; f < 1 + trial % 4; ++f) {
        const size_t limit = kind == 1 ? std::min(header, good.size()) : good.size();
        bytes[std::uniform_int_distribution<size_t>(0, limit - 1)(rng)] = static_cast<char>(rng() & 0xff);
      }
    }
    ExpectLoadsOrDataError(
        [&] {
          BiLipNet net(BiLipNetParams::FromTensorFile(ParseSafetensors(bytes, "fuzz.safetensors"), "fuzz.safetensors"));
          PointBatch y;
          net.Evaluate(PointBatch::Random(2, 4), &y);
        },
        "trial " + std::to_string(trial));
  }
}

TEST(FuzzInputsTest, CorruptedPointFilesNeverCrash) {
  const std::string good = "{\"points\": [[0.1, 0.2], [0.3, 0.4], [1e-3, -2.5]]}";
  const std::string csv = "x,y\n0.1,0.2\n0.3,0.4\n";
  std::mt19937_64 rng(5);
  const std::string alphabet = "[]{},.:\"-+e0123456789 \nnaNinf";
  for (int trial = 0; trial < 400; ++trial) {
    std::string text = trial % 2 ? good : csv;
    for (int f = 0; f < 1 + trial % 3; ++f)
      text[std::uniform_int_distribution<size_t>(0, text.size() - 1)(rng)] =
          alphabet[std::uniform_int_distribution<size_t>(0, alphabet.size() - 1)(rng)];
    ExpectLoadsOrDataError([&] { ParsePoints(text, "fuzz.json", 2); }, text);
  }
}

}  // namespace
}  // namespace diffeocert
