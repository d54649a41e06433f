#include "crc32.h"

#include <array>

namespace sigmad::server {
namespace {

constexpr std::uint32_t kPolynomial = 0xEDB88320u;

// table[b]: the CRC register after shifting byte b through eight steps.
constexpr std::array<std::uint32_t, 256> MakeTable() {
  std::array<std::uint32_t, 256> table{};
  for (std::uint32_t b = 0; b < 256; ++b) {
    std::uint32_t r = b;
    for (int k = 0; k < 8; ++k) r = (r & 1u) ? (r >> 1) ^ kPolynomial : r >> 1;
    table[b] = r;
  }
  return table;
}

constexpr std::array<std::uint32_t, 256> kTable = MakeTable();

}  // namespace

std::uint32_t Crc32(std::string_view data, std::uint32_t crc) {
  std::uint32_t r = ~crc;
  for (const char c : data) {
    r = kTable[(r ^ static_cast<unsigned char>(c)) & 0xFFu] ^ (r >> 8);
  }
  return ~r;
}

}  // namespace sigmad::server
