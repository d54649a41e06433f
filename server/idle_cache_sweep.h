// Gives idle sessions' caches back (--cache-idle-s): a background loop
// that, twice per idle period, posts Session::ReleaseCaches to every
// session idle that long that holds caches, so that a session waits at
// most 1.5 periods. The bytes they free go back to malloc, not to the
// system: after a sweep that released some (they have run by the next),
// malloc_trim returns the free pages, so that the RSS falls too.
#pragma once

#include <chrono>
#include <memory>

#include "background_loop.h"
#include "session_registry.h"

namespace sigmad::server {

class IdleCacheSweep {
 public:
  // `registry` must outlive this; `idle` > 0.
  IdleCacheSweep(SessionRegistry& registry, std::chrono::seconds idle);
  // Posts to the sessions no more.
  ~IdleCacheSweep() = default;

 private:
  void Sweep();

  SessionRegistry& registry_;
  const std::chrono::seconds idle_;
  bool released_last_sweep_ = false;
  std::unique_ptr<BackgroundLoop> loop_;  // last: stops before the rest go
};

}  // namespace sigmad::server
