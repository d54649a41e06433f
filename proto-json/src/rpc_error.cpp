#include "sigmad/proto/rpc_error.h"

#include <utility>

#include "sigmad/error.h"

namespace sigmad {

using nlohmann::json;

const char* RpcErrorCodeName(RpcErrorCode code) {
  switch (code) {
    case RpcErrorCode::kParseError:
      return "parse error";
    case RpcErrorCode::kInvalidRequest:
      return "invalid request";
    case RpcErrorCode::kMethodNotFound:
      return "method not found";
    case RpcErrorCode::kInvalidParams:
      return "invalid params";
    case RpcErrorCode::kInternalError:
      return "internal error";
    case RpcErrorCode::kUnknownSession:
      return "unknown session";
    case RpcErrorCode::kUnknownJob:
      return "unknown job";
    case RpcErrorCode::kUnauthorized:
      return "unauthorized";
    case RpcErrorCode::kLimitExceeded:
      return "limit exceeded";
    case RpcErrorCode::kBusy:
      return "busy";
    case RpcErrorCode::kJobNotFinished:
      return "job not finished";
    case RpcErrorCode::kIndeterminate:
      return "indeterminate";
  }
  return "error";
}

RpcError::RpcError(RpcErrorCode code, std::string message, json data)
    : std::runtime_error(std::move(message)),
      code_(code),
      data_(std::move(data)) {}

json RpcError::ToJson() const {
  json out = {{"code", static_cast<int>(code_)}, {"message", what()}};
  if (!data_.is_null()) out["data"] = data_;
  return out;
}

namespace {

// The JSON path a params error names first ("params.factors[1].beacon:
// unknown beacon 4" → "params.factors[1].beacon"); "params" when the
// message names none, so that every -32602 has data.field (PROTOCOL.md).
std::string FieldOf(const std::string& message) {
  const std::size_t colon = message.find(": ");
  if (message.rfind("params", 0) == 0 && colon != std::string::npos &&
      message.find(' ') >= colon) {
    return message.substr(0, colon);
  }
  return "params";
}

}  // namespace

RpcError ToRpcError(const std::exception& e) {
  if (const auto* rpc = dynamic_cast<const RpcError*>(&e)) return *rpc;
  if (const auto* indeterminate =
          dynamic_cast<const IndeterminateSystemError*>(&e)) {
    return RpcError(RpcErrorCode::kIndeterminate, indeterminate->what(),
                    {{"key", indeterminate->key()}});
  }
  if (const auto* error = dynamic_cast<const Error*>(&e)) {
    switch (error->code()) {
      case ErrorCode::kInvalidArgument:
      case ErrorCode::kParse:
      case ErrorCode::kNotFound:
        return RpcError(RpcErrorCode::kInvalidParams, error->what(),
                        {{"field", FieldOf(error->what())}});
      case ErrorCode::kCancelled:
        return RpcError(
            RpcErrorCode::kBusy,
            std::string("the request was cancelled: ") + error->what(),
            {{"reason", "cancelled"}});
      case ErrorCode::kIo:
        return RpcError(RpcErrorCode::kInternalError,
                        "internal error: the server could not read or write "
                        "its data; see the server log",
                        {{"kind", ErrorCodeName(error->code())},
                         {"detail", error->what()}});
      case ErrorCode::kIndeterminate:  // handled above unless sliced
      case ErrorCode::kInternal:
        break;
    }
    return RpcError(
        RpcErrorCode::kInternalError,
        "internal error; the request was not completed, see the "
        "server log",
        {{"kind", ErrorCodeName(error->code())}, {"detail", error->what()}});
  }
  return RpcError(RpcErrorCode::kInternalError,
                  "internal error; the request was not completed, see the "
                  "server log",
                  {{"kind", "exception"}, {"detail", e.what()}});
}

RpcError ToRpcError(std::exception_ptr e) {
  try {
    if (e) std::rethrow_exception(e);
  } catch (const std::exception& caught) {
    return ToRpcError(caught);
  } catch (...) {
  }
  return RpcError(RpcErrorCode::kInternalError,
                  "internal error; the request was not completed, see the "
                  "server log",
                  {{"kind", "unknown exception"}});
}

}  // namespace sigmad
