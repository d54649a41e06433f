#include "update_result.h"

#include "sigmad/proto/json_text.h"

namespace sigmad::server {

std::string UpdateResultText(const UpdateOutcome& outcome, double update_us) {
  std::string out;
  // About 90 bytes a pose, 150 for the rest and 64 for the envelope the
  // Responder puts around it in place: one allocation for the whole line.
  out.reserve(224 + 96 * outcome.estimate.size());
  out += R"({"estimate":[)";
  for (std::size_t i = 0; i < outcome.estimate.size(); ++i) {
    const PoseEstimate& p = outcome.estimate[i];
    out += i == 0 ? R"({"key":)" : R"(,{"key":)";
    AppendJsonInteger(out, p.key);
    out += R"(,"pose":[)";
    if (p.pose3) {  // an se3 session's: [x, y, z, qw, qx, qy, qz]
      const Vector7 v = p.pose3->Vector();
      for (int k = 0; k < 7; ++k) {
        if (k > 0) out += ',';
        AppendJsonDouble(out, v[k]);
      }
      out += "]}";
      continue;
    }
    AppendJsonDouble(out, p.pose.x());
    out += ',';
    AppendJsonDouble(out, p.pose.y());
    out += ',';
    AppendJsonDouble(out, p.pose.theta());
    out += "]}";
  }
  out += R"(],"factors":)";
  AppendJsonInteger(out, outcome.factors);
  out += R"(,"poses":)";
  AppendJsonInteger(out, outcome.poses);
  out += R"(,"stats":{"cliques_recomputed":)";
  AppendJsonInteger(out, outcome.cliques_recomputed);
  out += R"(,"update_us":)";
  AppendJsonDouble(out, update_us);
  out += R"(,"updates":)";
  AppendJsonInteger(out, outcome.updates);
  out += R"(,"variables_reeliminated":)";
  AppendJsonInteger(out, outcome.variables_reeliminated);
  out += R"(,"variables_relinearized":)";
  AppendJsonInteger(out, outcome.variables_relinearized);
  out += "}}";
  return out;
}

}  // namespace sigmad::server
