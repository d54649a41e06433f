#include "crc32.h"

#include <array>

namespace sigmad::server {
namespace {

constexpr std::uint32_t kPolynomial = 0xEDB88320u;

using Tables = std::array<std::array<std::uint32_t, 256>, 8>;

// Slicing-by-8: tables[0][b] is the CRC register after shifting byte b
// through eight steps; tables[k][b] the same followed by k zero bytes, so
// that eight bytes are folded in with eight lookups and no dependency
// between them.
constexpr Tables MakeTables() {
  Tables tables{};
  for (std::uint32_t b = 0; b < 256; ++b) {
    std::uint32_t r = b;
    for (int k = 0; k < 8; ++k) r = (r & 1u) ? (r >> 1) ^ kPolynomial : r >> 1;
    tables[0][b] = r;
  }
  for (std::size_t k = 1; k < 8; ++k) {
    for (std::uint32_t b = 0; b < 256; ++b) {
      const std::uint32_t prev = tables[k - 1][b];
      tables[k][b] = (prev >> 8) ^ tables[0][prev & 0xFFu];
    }
  }
  return tables;
}

constexpr Tables kTables = MakeTables();

std::uint32_t Byte(const char* p, int i) {
  return static_cast<unsigned char>(p[i]);
}

}  // namespace

std::uint32_t Crc32(std::string_view data, std::uint32_t crc) {
  std::uint32_t r = ~crc;
  const char* p = data.data();
  std::size_t n = data.size();
  for (; n >= 8; n -= 8, p += 8) {
    const std::uint32_t lo = r ^ (Byte(p, 0) | Byte(p, 1) << 8 |
                                  Byte(p, 2) << 16 | Byte(p, 3) << 24);
    r = kTables[7][lo & 0xFFu] ^ kTables[6][(lo >> 8) & 0xFFu] ^
        kTables[5][(lo >> 16) & 0xFFu] ^ kTables[4][lo >> 24] ^
        kTables[3][Byte(p, 4)] ^ kTables[2][Byte(p, 5)] ^
        kTables[1][Byte(p, 6)] ^ kTables[0][Byte(p, 7)];
  }
  for (; n > 0; --n, ++p) {
    r = kTables[0][(r ^ Byte(p, 0)) & 0xFFu] ^ (r >> 8);
  }
  return ~r;
}

}  // namespace sigmad::server
