#include "lib/request_frame.h"

#include <array>
#include <charconv>
#include <nlohmann/json.hpp>

namespace sigmad::client {

const std::string& RequestFrame::Build(std::uint64_t id,
                                       const std::string& method,
                                       std::string_view params_json) {
  if (method != method_ || quoted_method_.empty()) {
    method_ = method;
    quoted_method_ = nlohmann::json(method).dump();
  }
  std::array<char, 24> digits{};
  char* end =
      std::to_chars(digits.data(), digits.data() + digits.size(), id).ptr;
  text_.clear();
  text_.append(R"({"jsonrpc":"2.0","id":)");
  text_.append(digits.data(), end);
  text_.append(R"(,"method":)");
  text_.append(quoted_method_);
  text_.append(R"(,"params":)");
  text_.append(params_json);
  text_.append("}\n");
  return text_;
}

}  // namespace sigmad::client
