// When an acknowledged record must be on stable storage (--fsync).
#pragma once

#include <optional>
#include <string_view>

namespace sigmad::server {

enum class FsyncPolicy {
  kAlways,    // fdatasync of the WAL before each acknowledgement
  kBatch,     // group commit: one fdatasync of the WAL per round, then the
              // round's acknowledgements
  kInterval,  // acknowledged once written to the OS; a background thread
              // fdatasyncs the WAL at most every fsync_interval_ms
  kNone,      // written to the OS only, never synced (survives a crash of
              // the daemon, not of the machine)
};

const char* FsyncPolicyName(FsyncPolicy policy);
std::optional<FsyncPolicy> ParseFsyncPolicy(std::string_view name);

}  // namespace sigmad::server
