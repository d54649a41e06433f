#include "lib/reply_scan.h"

#include <array>
#include <charconv>

namespace sigmad::client {
namespace {

// Deeper lines are left to the full parser.
constexpr std::size_t kMaxDepth = 64;

class Scanner {
 public:
  explicit Scanner(std::string_view text) : text_(text) {}

  bool AtEnd() {
    SkipSpace();
    return pos_ == text_.size();
  }

  // Consumes `c` (after any whitespace) if it is next.
  bool Take(char c) {
    SkipSpace();
    if (pos_ < text_.size() && text_[pos_] == c) {
      ++pos_;
      return true;
    }
    return false;
  }

  // A string, its raw text (escapes left as they are) into *raw.
  bool String(std::string_view* raw) {
    if (!Take('"')) return false;
    const std::size_t begin = pos_;
    while (pos_ < text_.size() && text_[pos_] != '"') {
      // An escape takes the next character with it (\" does not close).
      pos_ += text_[pos_] == '\\' ? 2 : 1;
    }
    if (pos_ >= text_.size()) return false;
    *raw = text_.substr(begin, pos_ - begin);
    ++pos_;
    return true;
  }

  // Any value, skipped; its text into *raw.
  bool Value(std::string_view* raw) {
    SkipSpace();
    const std::size_t begin = pos_;
    if (pos_ >= text_.size()) return false;
    const char c = text_[pos_];
    bool ok = false;
    if (c == '"') {
      std::string_view ignored;
      ok = String(&ignored);
    } else if (c == '{' || c == '[') {
      ok = Nested();
    } else {
      ok = Scalar();
    }
    *raw = text_.substr(begin, pos_ - begin);
    return ok;
  }

 private:
  void SkipSpace() {
    while (pos_ < text_.size() &&
           (text_[pos_] == ' ' || text_[pos_] == '\t' || text_[pos_] == '\r' ||
            text_[pos_] == '\n')) {
      ++pos_;
    }
  }

  // A number, true, false or null: up to the next delimiter, not empty.
  bool Scalar() {
    const std::size_t begin = pos_;
    while (pos_ < text_.size()) {
      const char c = text_[pos_];
      if (c == ',' || c == '}' || c == ']' || c == ' ' || c == '\t' ||
          c == '\r' || c == '\n' || c == '"' || c == '{' || c == '[' ||
          c == ':') {
        break;
      }
      ++pos_;
    }
    return pos_ > begin;
  }

  // An object or array from its opening bracket to the matching closing one;
  // strings inside are skipped whole, so their brackets do not count.
  bool Nested() {
    std::array<char, kMaxDepth> closers{};
    std::size_t depth = 0;
    while (pos_ < text_.size()) {
      const char c = text_[pos_];
      if (c == '"') {
        std::string_view ignored;
        if (!String(&ignored)) return false;
        continue;
      }
      ++pos_;
      if (c == '{' || c == '[') {
        if (depth == kMaxDepth) return false;
        closers[depth++] = c == '{' ? '}' : ']';
      } else if (c == '}' || c == ']') {
        if (depth == 0 || closers[--depth] != c) return false;
        if (depth == 0) return true;
      }
    }
    return false;
  }

  std::string_view text_;
  std::size_t pos_ = 0;
};

std::optional<std::uint64_t> Unsigned(std::string_view text) {
  std::uint64_t value = 0;
  const char* end = text.data() + text.size();
  const auto [ptr, error] = std::from_chars(text.data(), end, value);
  if (error != std::errc() || ptr != end) return std::nullopt;
  return value;
}

// Records one member; false for a name the shape cannot trust (escaped, so
// it might spell a member it looks for, or one seen before).
bool AddMember(std::string_view name, std::string_view value, ReplyShape* shape,
               bool* seen_id) {
  if (name.find('\\') != std::string_view::npos) return false;
  bool* flag = nullptr;
  if (name == "id") {
    flag = seen_id;
    shape->id = Unsigned(value);
  } else if (name == "result") {
    flag = &shape->has_result;
  } else if (name == "error") {
    flag = &shape->has_error;
  } else if (name == "method") {
    flag = &shape->has_method;
  }
  if (flag == nullptr) return true;
  if (*flag) return false;
  *flag = true;
  return true;
}

}  // namespace

std::optional<ReplyShape> ScanReply(std::string_view line) {
  Scanner scan(line);
  ReplyShape shape;
  bool seen_id = false;
  if (!scan.Take('{')) return std::nullopt;
  if (!scan.Take('}')) {
    do {
      std::string_view name;
      std::string_view value;
      if (!scan.String(&name) || !scan.Take(':') || !scan.Value(&value) ||
          !AddMember(name, value, &shape, &seen_id)) {
        return std::nullopt;
      }
    } while (scan.Take(','));
    if (!scan.Take('}')) return std::nullopt;
  }
  if (!scan.AtEnd()) return std::nullopt;
  return shape;
}

}  // namespace sigmad::client
