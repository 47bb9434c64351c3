// SHA-256 of inputs, for the provenance fields of certificates and plans.
#pragma once

#include <array>
#include <cstddef>
#include <string>
#include <string_view>

namespace diffeocert {

// Incremental SHA-256 (GNU Nettle: SHA-NI where the CPU has it, no library
// initialisation; OpenSSL's EVP interface spent ~3 ms per process loading
// its providers before the first digest, a tenth of a small model's gate).
class Sha256 {
 public:
  Sha256();
  void Update(std::string_view bytes);
  std::string HexDigest();  // lower-case hex; the object is reset afterwards

 private:
  alignas(16) std::array<unsigned char, 128> state_;  // struct sha256_ctx, kept opaque (Nettle stays in the .cpp)
};

// Lower-case hex SHA-256 of a byte string.
std::string Sha256Hex(std::string_view bytes);

}  // namespace diffeocert
