// NDJSON framing: a byte stream cut into lines ending with '\n'.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

namespace sigmad {

inline constexpr std::size_t kDefaultMaxFrameBytes = 1 << 20;  // 1 MiB

class LineFramer {
 public:
  // A frame holds at most `max_frame_bytes` bytes, not counting its "\n" or
  // "\r\n".
  explicit LineFramer(std::size_t max_frame_bytes = kDefaultMaxFrameBytes);

  // Feeds bytes; every complete line (without its '\n', a trailing '\r'
  // stripped; empty lines included) is appended to *out in order. Returns
  // false once a line exceeds the limit, as soon as its partial length shows
  // it (the lines completed before it are still appended); the framer then
  // drops its buffer and refuses all further input (returns false).
  bool Feed(std::string_view bytes, std::vector<std::string>* out);

  bool overflowed() const { return overflowed_; }
  // Bytes of the incomplete line held back.
  std::size_t buffered() const { return partial_.size(); }
  std::size_t max_frame_bytes() const { return max_frame_bytes_; }

 private:
  bool Overflow();

  std::size_t max_frame_bytes_;
  std::string partial_;
  bool overflowed_ = false;
};

}  // namespace sigmad
