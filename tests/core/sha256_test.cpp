// SHA-256 of inputs (src/sha256.h) against FIPS 180-2's examples and against
// coreutils' sha256sum, an independent implementation.
#include <diffeocert/src/sha256.h>

#include <gtest/gtest.h>

#include <cstdio>
#include <string>

#include "tests/support/test_support.h"
#include <diffeocert/src/file_io.h>
#include <diffeocert/src/safetensors.h>

namespace diffeocert {
namespace {

TEST(Sha256Test, FipsExamples) {
  EXPECT_EQ(Sha256Hex(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(Sha256Hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(Sha256Hex("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq"),
            "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
  EXPECT_EQ(Sha256Hex(std::string(1000000, 'a')), "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
}

TEST(Sha256Test, UpdatesInPiecesGiveTheWholeDigestAndDigestResets) {
  std::string bytes;
  for (int i = 0; i < 1000; ++i) bytes.push_back(static_cast<char>(i * 37 % 251));
  const std::string whole = Sha256Hex(bytes);
  for (size_t cut : {size_t{0}, size_t{1}, size_t{63}, size_t{64}, size_t{65}, size_t{999}, size_t{1000}}) {
    Sha256 h;
    h.Update(std::string_view(bytes).substr(0, cut));
    h.Update(std::string_view(bytes).substr(cut));
    EXPECT_EQ(h.HexDigest(), whole) << "cut at " << cut;
    h.Update("abc");  // the digest re-initialised the state
    EXPECT_EQ(h.HexDigest(), Sha256Hex("abc"));
  }
}

TEST(Sha256Test, ModelHashIsCoreutilsSha256sum) {
  const std::string path = testing::TestVector("tv_paper_size.safetensors");
  FILE* p = popen(("sha256sum '" + path + "'").c_str(), "r");
  ASSERT_NE(p, nullptr);
  char buf[65] = {0};
  ASSERT_EQ(std::fread(buf, 1, 64, p), 64u);
  pclose(p);
  EXPECT_EQ(ReadSafetensors(path).sha256, std::string(buf));
  EXPECT_EQ(Sha256Hex(ReadFileToString(path)), std::string(buf));
}

}  // namespace
}  // namespace diffeocert
