#include "lib/request_table.h"

#include <utility>

namespace sigmad::client {

void RequestTable::Keep(Response r) {
  const std::uint64_t key = r.id;
  pending_.erase(key);
  ready_.emplace(key, std::move(r));
  ready_order_.push_back(key);
}

std::optional<Response> RequestTable::Take(std::uint64_t id) {
  const auto it = ready_.find(id);
  if (it == ready_.end()) return std::nullopt;
  Response r = std::move(it->second);
  ready_.erase(it);
  return r;
}

std::optional<Response> RequestTable::TakeAny() {
  while (!ready_order_.empty()) {
    const std::uint64_t key = ready_order_.front();
    ready_order_.pop_front();
    const auto it = ready_.find(key);
    if (it == ready_.end()) continue;  // taken by Take(id)
    Response r = std::move(it->second);
    ready_.erase(it);
    return r;
  }
  return std::nullopt;
}

void RequestTable::ForgetArrived() {
  ready_.clear();
  ready_order_.clear();
}

}  // namespace sigmad::client
