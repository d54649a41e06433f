// A configured limit a request would pass: too many sessions, or more
// memory than --max-session-bytes / --max-memory-bytes allow. The service
// answers it -32004 with `data` (null when there is nothing to add).
#pragma once

#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <utility>

namespace sigmad::server {

class LimitError : public std::runtime_error {
 public:
  explicit LimitError(const std::string& what, nlohmann::json data = nullptr)
      : std::runtime_error(what), data_(std::move(data)) {}
  const nlohmann::json& data() const { return data_; }

 private:
  nlohmann::json data_;
};

}  // namespace sigmad::server
