// Little-endian integers in byte strings, for the store's file formats.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

namespace sigmad::server {

template <typename T>
void PutLittleEndian(std::string& out, T v) {
  for (std::size_t i = 0; i < sizeof(T); ++i) {
    out.push_back(static_cast<char>(v >> (8 * i)));
  }
}

// The caller checks that `bytes` holds sizeof(T) bytes from `at`.
template <typename T>
T GetLittleEndian(std::string_view bytes, std::size_t at) {
  T v = 0;
  for (std::size_t i = 0; i < sizeof(T); ++i) {
    v |= static_cast<T>(static_cast<unsigned char>(bytes[at + i])) << (8 * i);
  }
  return v;
}

}  // namespace sigmad::server
