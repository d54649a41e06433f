// JSON-RPC 2.0 errors of the sigmad protocol (PROTOCOL.md, "Errors"), and
// the one place where engine exceptions become them.
#pragma once

#include <exception>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>

namespace sigmad {

enum class RpcErrorCode : int {
  kParseError = -32700,
  kInvalidRequest = -32600,
  kMethodNotFound = -32601,
  kInvalidParams = -32602,
  kInternalError = -32603,
  kUnknownSession = -32001,
  kUnknownJob = -32002,
  kUnauthorized = -32003,
  kLimitExceeded = -32004,
  kBusy = -32005,
  kJobNotFinished = -32006,
  kIndeterminate = -32010,
};

// "parse error", "invalid request", ... as in PROTOCOL.md's table.
const char* RpcErrorCodeName(RpcErrorCode code);

class RpcError : public std::runtime_error {
 public:
  // `data` null: the error object has no "data" member.
  RpcError(RpcErrorCode code, std::string message,
           nlohmann::json data = nullptr);

  RpcErrorCode code() const { return code_; }
  const nlohmann::json& data() const { return data_; }
  // {"code": int, "message": str, "data"?: ...}
  nlohmann::json ToJson() const;

 private:
  RpcErrorCode code_;
  nlohmann::json data_;
};

// The mapping, by the exception's dynamic type:
//   RpcError                             itself
//   InvalidArgumentError, ParseError,
//   NotFoundError                        -32602 invalid params, its message
//   IndeterminateSystemError             -32010 indeterminate, data {"key"}
//   CancelledError                       -32005 busy, data
//                                        {"reason": "cancelled"}
//   IoError, other sigmad::Error,
//   any other std::exception             -32603 internal error with a
//                                        generic message; data {"detail":
//                                        what(), "kind": ...} for the log
// (An unknown session or job is an RpcError the server throws itself.)
RpcError ToRpcError(const std::exception& e);
// The same for any exception_ptr; a non-std exception is -32603.
RpcError ToRpcError(std::exception_ptr e);

}  // namespace sigmad
