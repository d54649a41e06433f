// The pipelining of one connection (client.h): the requests sent whose
// responses have not arrived, and the responses that arrived and were not
// taken yet, in arrival order.
#pragma once

#include <cstddef>
#include <cstdint>
#include <deque>
#include <optional>
#include <unordered_map>
#include <unordered_set>

#include "lib/client.h"

namespace sigmad::client {

class RequestTable {
 public:
  // Request `id` was written; its response is awaited.
  void Sent(std::uint64_t id) { pending_.insert(id); }
  bool InFlight(std::uint64_t id) const { return pending_.contains(id); }
  // Requests sent whose responses have not arrived.
  std::size_t in_flight() const { return pending_.size(); }

  // The response to request `r.id`, in flight until now.
  void Keep(Response r);
  // The response to request `id` if it has arrived; it is taken.
  std::optional<Response> Take(std::uint64_t id);
  // The earliest arrived of the responses not taken yet; it is taken.
  std::optional<Response> TakeAny();

  // The requests in flight are lost (their connection closed); responses
  // that arrived stay.
  void ForgetInFlight() { pending_.clear(); }
  // The responses that arrived and were not taken are dropped.
  void ForgetArrived();

 private:
  std::unordered_set<std::uint64_t> pending_;
  std::unordered_map<std::uint64_t, Response> ready_;
  // Arrival order of ready_'s keys; a key taken by Take(id) stays until
  // TakeAny passes it.
  std::deque<std::uint64_t> ready_order_;
};

}  // namespace sigmad::client
