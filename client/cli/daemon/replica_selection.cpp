#include "cli/daemon/replica_selection.h"

#include <map>
#include <set>

#include "sigmad/error.h"

namespace sigmad::cli {
namespace {

using nlohmann::json;

// Where one selection's sessions are: replica -> how many.
using Counts = std::map<std::string, std::size_t>;

Counts LocateIds(const Replicas& replicas, json& selection) {
  Counts counts;
  for (json& id : selection.at("sessions")) {
    const ReplicaId where = replicas.Resolve(id.get<std::string>(), "session");
    ++counts[where.replica];
    id = where.id;
  }
  return counts;
}

Counts LocateTag(Replicas& replicas, const std::string& tag) {
  Counts counts;
  if (!replicas.several()) return {{replicas.names().front(), 1}};
  for (const std::string& replica : replicas.names()) {
    const json list = replicas.At(replica).Call("session.list", {{"tag", tag}});
    const std::size_t n = list.at("sessions").size();
    if (n > 0) counts[replica] = n;
  }
  if (counts.empty()) counts[replicas.PlaceOf(tag)] = 0;
  return counts;
}

std::string Describe(const json& selection, const Counts& counts) {
  std::string text = selection.contains("tag")
                         ? "tag '" + selection["tag"].get<std::string>() + "'"
                         : std::string("the ids");
  const char* separator = ": ";
  for (const auto& [replica, n] : counts) {
    text += separator + std::to_string(n) + " on " + replica;
    separator = ", ";
  }
  return text;
}

}  // namespace

std::string ReplicaOfSelections(Replicas& replicas,
                                const std::vector<json*>& selections) {
  std::set<std::string> used;
  std::string where;
  for (json* selection : selections) {
    const Counts counts =
        selection->contains("sessions")
            ? LocateIds(replicas, *selection)
            : LocateTag(replicas, selection->at("tag").get<std::string>());
    for (const auto& [replica, n] : counts) used.insert(replica);
    where += (where.empty() ? "" : "; ") + Describe(*selection, counts);
  }
  if (used.size() != 1) {
    throw InvalidArgumentError(
        "the sessions are on " + std::to_string(used.size()) + " daemons (" +
        where +
        "); a learning request runs on one: stream a job's sessions with the "
        "same first tag, which places them on one replica (sigmactl stream "
        "FILE --tag RUN --tag train)");
  }
  return *used.begin();
}

}  // namespace sigmad::cli
