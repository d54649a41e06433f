// The engine's exceptions: one base class carrying a code, so that callers
// (the protocol dispatcher, the CLI) map every failure in one place.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>

namespace sigmad {

enum class ErrorCode : std::uint8_t {
  kInvalidArgument,  // a value outside its domain (sigma <= 0, unknown key)
  kParse,            // malformed text input (files, datasets)
  kIo,               // a file could not be opened, read or written
  kIndeterminate,    // the linear system is not positive definite
  kNotFound,         // a key, session or job that does not exist
  kCancelled,        // cooperative cancellation was requested
  kInternal,         // a broken invariant: a bug
};

// Short stable name of a code ("invalid_argument", ...).
const char* ErrorCodeName(ErrorCode code);

class Error : public std::runtime_error {
 public:
  Error(ErrorCode code, const std::string& message)
      : std::runtime_error(message), code_(code) {}
  ErrorCode code() const { return code_; }

 private:
  ErrorCode code_;
};

class InvalidArgumentError : public Error {
 public:
  explicit InvalidArgumentError(const std::string& message)
      : Error(ErrorCode::kInvalidArgument, message) {}
};

class NotFoundError : public Error {
 public:
  explicit NotFoundError(const std::string& message)
      : Error(ErrorCode::kNotFound, message) {}
};

class IoError : public Error {
 public:
  explicit IoError(const std::string& message)
      : Error(ErrorCode::kIo, message) {}
};

// Malformed input text; line() is 1-based, 0 when not known.
class ParseError : public Error {
 public:
  ParseError(const std::string& source, int line, const std::string& message)
      : Error(ErrorCode::kParse, Format(source, line, message)), line_(line) {}
  int line() const { return line_; }

 private:
  // "source:line: message" (or "source: message" when line is 0).
  static std::string Format(const std::string& source, int line,
                            const std::string& message);

  int line_;
};

// The information matrix is not positive definite: some variable is not
// constrained. key() names the first variable where elimination failed.
class IndeterminateSystemError : public Error {
 public:
  IndeterminateSystemError(std::uint64_t key, const std::string& message)
      : Error(ErrorCode::kIndeterminate, message), key_(key) {}
  std::uint64_t key() const { return key_; }

 private:
  std::uint64_t key_;
};

class CancelledError : public Error {
 public:
  explicit CancelledError(const std::string& message)
      : Error(ErrorCode::kCancelled, message) {}
};

}  // namespace sigmad
