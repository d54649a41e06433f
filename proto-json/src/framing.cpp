#include "sigmad/proto/framing.h"

#include <cstring>
#include <utility>

namespace sigmad {

LineFramer::LineFramer(std::size_t max_frame_bytes)
    : max_frame_bytes_(max_frame_bytes) {}

bool LineFramer::Overflow() {
  overflowed_ = true;
  std::string().swap(partial_);
  return false;
}

bool LineFramer::Feed(std::string_view bytes, std::vector<std::string>* out) {
  if (overflowed_) return false;
  while (!bytes.empty()) {
    const void* found = std::memchr(bytes.data(), '\n', bytes.size());
    if (found == nullptr) {
      // An incomplete line: its final '\r' may still be stripped.
      const std::size_t length = partial_.size() + bytes.size();
      if (length > max_frame_bytes_ + 1 ||
          (length == max_frame_bytes_ + 1 && bytes.back() != '\r')) {
        return Overflow();
      }
      partial_.append(bytes);
      return true;
    }
    const std::size_t end = static_cast<std::size_t>(
        static_cast<const char*>(found) - bytes.data());
    std::string line = std::move(partial_);
    partial_.clear();
    line.append(bytes.substr(0, end));
    bytes.remove_prefix(end + 1);
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.size() > max_frame_bytes_) return Overflow();
    out->push_back(std::move(line));
  }
  return true;
}

}  // namespace sigmad
