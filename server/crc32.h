// CRC-32 (IEEE 802.3, reflected polynomial 0xEDB88320, initial value and
// final xor 0xFFFFFFFF: the checksum of zlib, PNG and gzip), for the store's
// record framing. Check value: Crc32("123456789") == 0xCBF43926.
#pragma once

#include <cstdint>
#include <string_view>

namespace sigmad::server {

// Continues `crc` (the value returned for the bytes before) over `data`.
std::uint32_t Crc32(std::string_view data, std::uint32_t crc = 0);

}  // namespace sigmad::server
