#include <diffeocert/src/sha256.h>

#include <nettle/sha2.h>

#include <new>

namespace diffeocert {

static_assert(sizeof(sha256_ctx) <= 128 && alignof(sha256_ctx) <= 16, "Sha256::state_ too small for sha256_ctx");

namespace {
sha256_ctx* Ctx(std::array<unsigned char, 128>& s) { return std::launder(reinterpret_cast<sha256_ctx*>(s.data())); }
}  // namespace

Sha256::Sha256() { sha256_init(new (state_.data()) sha256_ctx); }

void Sha256::Update(std::string_view bytes) {
  sha256_update(Ctx(state_), bytes.size(), reinterpret_cast<const uint8_t*>(bytes.data()));
}

std::string Sha256::HexDigest() {
  uint8_t digest[SHA256_DIGEST_SIZE];
  sha256_digest(Ctx(state_), SHA256_DIGEST_SIZE, digest);  // also re-initialises the context
  static const char* kHex = "0123456789abcdef";
  std::string out;
  out.reserve(size_t{2} * SHA256_DIGEST_SIZE);
  for (uint8_t b : digest) {
    out.push_back(kHex[b >> 4]);
    out.push_back(kHex[b & 15]);
  }
  return out;
}

std::string Sha256Hex(std::string_view bytes) {
  Sha256 h;
  h.Update(bytes);
  return h.HexDigest();
}

}  // namespace diffeocert
