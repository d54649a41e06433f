// Internal: a cursor over JSON text that reads only its plainest forms, for
// readers that take a fast path on common frames and leave every other
// frame to the DOM parser (json_limits.h). Each read returns false on
// anything outside those forms, valid JSON or not: the caller then gives
// up on the frame, never reports an error from here. What it does accept it
// reads to the same values as nlohmann's parser:
//   strings  bytes 0x20-0x7e other than '"' and '\' (no escapes, ASCII
//            only, so no UTF-8 to check);
//   numbers  JSON's grammar; an integer of at most 18 digits is exact (as
//            nlohmann's int64/uint64), a fraction or exponent is read by
//            std::from_chars, correctly rounded as strtod is, and refused
//            when out of range; longer integers (which nlohmann reads as
//            doubles) are refused.
#pragma once

#include <charconv>
#include <cstddef>
#include <cstdint>
#include <string_view>
#include <system_error>

namespace sigmad::proto_internal {

class PlainJsonScanner {
 public:
  explicit PlainJsonScanner(std::string_view text) : text_(text) {}

  // Skips whitespace; whether the next byte is c (not consumed).
  bool Next(char c) {
    SkipSpace();
    return pos_ < text_.size() && text_[pos_] == c;
  }
  // Skips whitespace, then consumes c.
  bool Consume(char c) {
    if (!Next(c)) return false;
    ++pos_;
    return true;
  }
  // Only whitespace is left.
  bool AtEnd() {
    SkipSpace();
    return pos_ == text_.size();
  }

  bool String(std::string_view* out) {
    if (!Consume('"')) return false;
    const std::size_t start = pos_;
    for (; pos_ < text_.size(); ++pos_) {
      const unsigned char c = static_cast<unsigned char>(text_[pos_]);
      if (c == '"') {
        *out = text_.substr(start, pos_ - start);
        ++pos_;
        return true;
      }
      if (c < 0x20 || c > 0x7e || c == '\\') return false;
    }
    return false;
  }

  bool Null() {
    SkipSpace();
    if (text_.substr(pos_, 4) != "null") return false;
    pos_ += 4;
    return true;
  }

  // A non-negative integer without sign, fraction or exponent.
  bool Unsigned(std::uint64_t* out) {
    Token token;
    if (!Scan(&token) || !token.integer || token.negative) return false;
    return Digits(token.text, out);
  }

  bool Number(double* out) {
    Token token;
    if (!Scan(&token)) return false;
    if (token.integer) {
      std::uint64_t magnitude = 0;
      if (!Digits(token.text.substr(token.negative ? 1 : 0), &magnitude)) {
        return false;
      }
      // As nlohmann holds it (int64 when signed: -0 is 0) and get<double>
      // converts it.
      const auto value = static_cast<std::int64_t>(magnitude);
      *out = static_cast<double>(token.negative ? -value : value);
      return true;
    }
    const char* end = token.text.data() + token.text.size();
    const auto [ptr, ec] = std::from_chars(token.text.data(), end, *out);
    return ec == std::errc() && ptr == end;
  }

 private:
  struct Token {
    std::string_view text;
    bool integer = true;
    bool negative = false;
  };
  static constexpr std::size_t kMaxDigits = 18;  // below 2^63 and 2^64

  void SkipSpace() {
    while (pos_ < text_.size() &&
           (text_[pos_] == ' ' || text_[pos_] == '\t' || text_[pos_] == '\n' ||
            text_[pos_] == '\r')) {
      ++pos_;
    }
  }
  bool Digit() const {
    return pos_ < text_.size() && text_[pos_] >= '0' && text_[pos_] <= '9';
  }
  bool At(char c) const { return pos_ < text_.size() && text_[pos_] == c; }
  void SkipDigits() {
    while (Digit()) ++pos_;
  }

  // -?(0|[1-9][0-9]*)(\.[0-9]+)?([eE][+-]?[0-9]+)?
  bool Scan(Token* token) {
    SkipSpace();
    const std::size_t start = pos_;
    token->negative = At('-');
    if (token->negative) ++pos_;
    if (At('0')) {
      ++pos_;
    } else if (Digit()) {
      SkipDigits();
    } else {
      return false;
    }
    if (At('.')) {
      token->integer = false;
      ++pos_;
      if (!Digit()) return false;
      SkipDigits();
    }
    if (At('e') || At('E')) {
      token->integer = false;
      ++pos_;
      if (At('+') || At('-')) ++pos_;
      if (!Digit()) return false;
      SkipDigits();
    }
    token->text = text_.substr(start, pos_ - start);
    return true;
  }

  static bool Digits(std::string_view digits, std::uint64_t* out) {
    if (digits.empty() || digits.size() > kMaxDigits) return false;
    std::uint64_t value = 0;
    for (const char c : digits) value = value * 10 + (c - '0');
    *out = value;
    return true;
  }

  std::string_view text_;
  std::size_t pos_ = 0;
};

}  // namespace sigmad::proto_internal
