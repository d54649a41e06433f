#include "sigmad/proto/rpc_error.h"

#include <gtest/gtest.h>

#include <stdexcept>
#include <string>

#include "sigmad/error.h"

namespace sigmad {
namespace {

using nlohmann::json;

TEST(RpcErrorCodeTest, ValuesOfTheTable) {
  EXPECT_EQ(static_cast<int>(RpcErrorCode::kParseError), -32700);
  EXPECT_EQ(static_cast<int>(RpcErrorCode::kInvalidRequest), -32600);
  EXPECT_EQ(static_cast<int>(RpcErrorCode::kMethodNotFound), -32601);
  EXPECT_EQ(static_cast<int>(RpcErrorCode::kInvalidParams), -32602);
  EXPECT_EQ(static_cast<int>(RpcErrorCode::kInternalError), -32603);
  EXPECT_EQ(static_cast<int>(RpcErrorCode::kUnknownSession), -32001);
  EXPECT_EQ(static_cast<int>(RpcErrorCode::kUnknownJob), -32002);
  EXPECT_EQ(static_cast<int>(RpcErrorCode::kUnauthorized), -32003);
  EXPECT_EQ(static_cast<int>(RpcErrorCode::kLimitExceeded), -32004);
  EXPECT_EQ(static_cast<int>(RpcErrorCode::kBusy), -32005);
  EXPECT_EQ(static_cast<int>(RpcErrorCode::kJobNotFinished), -32006);
  EXPECT_EQ(static_cast<int>(RpcErrorCode::kIndeterminate), -32010);
  EXPECT_STREQ(RpcErrorCodeName(RpcErrorCode::kBusy), "busy");
}

TEST(RpcErrorTest, ToJsonOmitsNullData) {
  EXPECT_EQ(RpcError(RpcErrorCode::kUnknownJob, "no job j-3").ToJson(),
            json({{"code", -32002}, {"message", "no job j-3"}}));
  const RpcError with_data(RpcErrorCode::kIndeterminate, "m", {{"key", 2}});
  EXPECT_EQ(with_data.ToJson().at("data"), json({{"key", 2}}));
  EXPECT_EQ(with_data.code(), RpcErrorCode::kIndeterminate);
}

struct MappingCase {
  std::exception_ptr exception;
  int code;
  std::string message_part;
};

TEST(ToRpcErrorTest, MappingTable) {
  const MappingCase cases[] = {
      {std::make_exception_ptr(InvalidArgumentError("sigma must be > 0")),
       -32602, "sigma must be > 0"},
      {std::make_exception_ptr(ParseError("params", 0, "bad")), -32602, "bad"},
      {std::make_exception_ptr(NotFoundError("no pose 9")), -32602,
       "no pose 9"},
      {std::make_exception_ptr(IndeterminateSystemError(4, "unconstrained")),
       -32010, "unconstrained"},
      {std::make_exception_ptr(CancelledError("shutting down")), -32005,
       "cancelled"},
      {std::make_exception_ptr(IoError("disk full /secret/path")), -32603,
       "internal error"},
      {std::make_exception_ptr(Error(ErrorCode::kInternal, "oops")), -32603,
       "internal error"},
      {std::make_exception_ptr(std::out_of_range("vector")), -32603,
       "internal error"},
      {std::make_exception_ptr(RpcError(RpcErrorCode::kUnknownSession, "s")),
       -32001, "s"},
      {std::make_exception_ptr(42), -32603, "internal error"},
  };
  for (const MappingCase& c : cases) {
    const RpcError e = ToRpcError(c.exception);
    EXPECT_EQ(static_cast<int>(e.code()), c.code) << e.what();
    EXPECT_NE(std::string(e.what()).find(c.message_part), std::string::npos)
        << e.what();
  }
}

TEST(ToRpcErrorTest, DataOfTheMappedErrors) {
  EXPECT_EQ(ToRpcError(IndeterminateSystemError(12, "x")).data(),
            json({{"key", 12}}));
  EXPECT_EQ(ToRpcError(CancelledError("x")).data(),
            json({{"reason", "cancelled"}}));
  const RpcError io = ToRpcError(IoError("disk full"));
  // The detail is for the log; the message stays generic.
  EXPECT_EQ(std::string(io.what()).find("disk full"), std::string::npos);
  EXPECT_EQ(io.data().at("detail"), "disk full");
  EXPECT_EQ(io.data().at("kind"), "io");
  EXPECT_EQ(ToRpcError(std::runtime_error("r")).data().at("detail"), "r");
  // Every -32602 names a field: the path its message starts with, or the
  // params as a whole.
  EXPECT_EQ(ToRpcError(InvalidArgumentError("x")).data(),
            json({{"field", "params"}}));
  EXPECT_EQ(ToRpcError(NotFoundError("params.keys[2]: no pose 9")).data(),
            json({{"field", "params.keys[2]"}}));
  EXPECT_EQ(ToRpcError(InvalidArgumentError("params x: y")).data(),
            json({{"field", "params"}}))
      << "a prefix with a space is not a path";
}

TEST(ToRpcErrorTest, NullExceptionPtrIsInternal) {
  EXPECT_EQ(ToRpcError(std::exception_ptr()).code(),
            RpcErrorCode::kInternalError);
}

}  // namespace
}  // namespace sigmad
