// SHA-256 (FIPS 180-4) of provenance inputs with OpenSSL's EVP digest API: the one crypto library the
// project already needs for DDS-Security, so no hand-written hash to maintain.
#include <openssl/evp.h>

#include <array>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <memory>
#include <string>
#include <string_view>

#include "rehab/core/error.hpp"
#include "rehab/io/load.hpp"

namespace rehab::io {

namespace {

// Incremental hasher, so a file is hashed in chunks instead of being read whole. An EVP failure (out of
// memory, a FIPS provider refusing SHA-256) is a std::runtime_error: not the input's fault.
class Sha256 final {
 public:
  Sha256() : ctx_(EVP_MD_CTX_new(), &EVP_MD_CTX_free) {
    if (!ctx_ || EVP_DigestInit_ex(ctx_.get(), EVP_sha256(), nullptr) != 1)
      throw std::runtime_error("SHA-256: OpenSSL EVP_DigestInit_ex failed");
  }
  void update(std::string_view bytes) {
    if (!bytes.empty() && EVP_DigestUpdate(ctx_.get(), bytes.data(), bytes.size()) != 1)
      throw std::runtime_error("SHA-256: OpenSSL EVP_DigestUpdate failed");
  }
  std::string hex_digest() {
    std::array<unsigned char, EVP_MAX_MD_SIZE> digest{};
    unsigned int length = 0;
    if (EVP_DigestFinal_ex(ctx_.get(), digest.data(), &length) != 1 || length != 32)
      throw std::runtime_error("SHA-256: OpenSSL EVP_DigestFinal_ex failed");
    static constexpr char kHexDigits[] = "0123456789abcdef";
    std::string hex;
    for (unsigned int i = 0; i < length; ++i) {
      hex += kHexDigits[digest[i] >> 4];
      hex += kHexDigits[digest[i] & 0xf];
    }
    return hex;
  }

 private:
  std::unique_ptr<EVP_MD_CTX, decltype(&EVP_MD_CTX_free)> ctx_;
};

}  // namespace

std::string sha256_hex(std::string_view bytes) {
  Sha256 hasher;
  hasher.update(bytes);
  return hasher.hex_digest();
}

std::string sha256_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  require(in.is_open(), path + ": cannot open file for hashing (" + std::strerror(errno) + ")");
  Sha256 hasher;
  std::array<char, 1 << 16> chunk{};
  while (in) {
    in.read(chunk.data(), static_cast<std::streamsize>(chunk.size()));
    hasher.update(std::string_view(chunk.data(), static_cast<std::size_t>(in.gcount())));
  }
  require(in.eof(), path + ": read error while hashing");
  return hasher.hex_digest();
}

}  // namespace rehab::io
