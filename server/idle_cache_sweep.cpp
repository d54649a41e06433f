#include "idle_cache_sweep.h"

#include <malloc.h>

#include <optional>
#include <vector>

namespace sigmad::server {

IdleCacheSweep::IdleCacheSweep(SessionRegistry& registry,
                               std::chrono::seconds idle)
    : registry_(registry),
      idle_(idle),
      loop_(std::make_unique<BackgroundLoop>(
          [this] { Sweep(); }, std::chrono::milliseconds(500 * idle.count()))) {
}

void IdleCacheSweep::Sweep() {
  if (released_last_sweep_) malloc_trim(0);
  released_last_sweep_ = false;
  for (const std::shared_ptr<Session>& s : registry_.List(std::nullopt)) {
    if (s->IdleWithCaches(idle_)) {
      s->Post([s] { s->ReleaseCaches(); });
      released_last_sweep_ = true;
    }
  }
}

}  // namespace sigmad::server
