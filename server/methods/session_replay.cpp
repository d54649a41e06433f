#include "methods/session_replay.h"

#include <nlohmann/json.hpp>
#include <string>

#include "compact_update.h"
#include "sigmad/error.h"
#include "sigmad/proto/messages.h"
#include "stored_record.h"

namespace sigmad::server {

using nlohmann::json;

void Replay(Session& s, const std::vector<std::string_view>& records) {
  for (std::size_t i = 0; i < records.size(); ++i) {
    if (IsCompactUpdate(records[i])) {
      s.Apply(DecodeCompactUpdate(records[i]));
      continue;
    }
    const json record = DecodeStoredRecord(records[i]);
    const std::string op = record.value("op", "");
    if (op == "create") {
      if (i != 0) throw IoError("a create record after the first");
    } else if (op == "snapshot") {
      if (i != 0) throw IoError("a snapshot record after the first");
      if (record.contains("update")) {
        s.Apply(ParseSessionUpdateParams(record.at("update"), s.space()));
      }
    } else if (op == "update") {
      s.Apply(ParseSessionUpdateParams(record.at("params"), s.space()));
    } else {
      throw IoError("record " + std::to_string(i) + ": unknown op \"" + op +
                    "\"");
    }
  }
}

Trajectory StoredStream(const Store& store, const Session& s) {
  const std::vector<std::string> records =
      store.ReadRecords(LogKind::kSession, s.id());
  const json first =
      records.empty() ? json() : DecodeStoredRecord(records.front());
  if (!first.is_object() || first.value("op", "") != "create") {
    throw IoError("the log of fixed-lag session " + s.id() +
                  " does not begin with its create record");
  }
  json params = first.at("params");
  if (json* smoother =
          params.contains("smoother") ? &params["smoother"] : nullptr;
      smoother != nullptr && smoother->is_object()) {
    smoother->erase("lag");
    smoother->erase("lag_batch");
    smoother->erase("lag_s");
    smoother->erase("lag_batch_s");
  }
  Session whole(s.id(), ParseSessionCreateParams(params),
                SessionQueue::Inline());
  Replay(whole, std::vector<std::string_view>(records.begin(), records.end()));
  return whole.stream();
}

}  // namespace sigmad::server
