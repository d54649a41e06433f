#include "sigmad/data/pose_graph_io.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <fstream>
#include <optional>
#include <ostream>
#include <string_view>
#include <unordered_map>
#include <utility>

#include "data/text_fields.h"
#include "sigmad/error.h"

namespace sigmad {
namespace {

using data_internal::AppendKey;
using data_internal::AppendNumber;
using data_internal::Cat;
using data_internal::ForEachLine;
using data_internal::ParseKeyField;
using data_internal::ParseNumberField;

// Known tags whose lines are skipped, with the reason the warning gives.
struct SkippedTag {
  std::string_view tag;
  std::string_view reason;
};
constexpr std::string_view kNoLandmarks = "landmarks are not supported";
constexpr std::array<SkippedTag, 7> kSkippedTags = {{
    {"BR", kNoLandmarks},
    {"VERTEX_XY", kNoLandmarks},
    {"EDGE_SE2_XY", kNoLandmarks},
    {"EDGE_BEARING_SE2_XY", kNoLandmarks},
    {"LANDMARK", kNoLandmarks},
    {"FIX",
     "fixed vertices are not supported; anchor the graph with a prior factor "
     "instead"},
    // TORO's "EQUIV a b" declares two poses the same place (w100.graph);
    // GTSAM's reader ignores it too, so the edges alone define the graph.
    {"EQUIV",
     "pose equivalences are not supported; the edges alone define "
     "the graph"},
}};

// Tags of 3-D pose graphs: rejected with a clearer message than "unknown".
constexpr std::array<std::string_view, 4> k3dTags = {
    "VERTEX_SE3:QUAT", "EDGE_SE3:QUAT", "VERTEX3", "EDGE3"};

// The longest supported line (an edge) has 12 tokens.
constexpr std::size_t kMaxTokens = 12;

using Tokens = data_internal::Tokens<kMaxTokens>;

class Parser {
 public:
  Parser(std::string_view text, const std::string& source)
      : text_(text), source_(source) {}

  PoseGraph Run() {
    ForEachLine<kMaxTokens>(text_, [this](const Tokens& tokens, int line) {
      line_ = line;
      ParseLine(tokens);
    });
    line_ = 0;

    PoseGraph out;
    for (const auto& [tag_index, count] : skipped_) {
      const SkippedTag& skipped = kSkippedTags[tag_index];
      out.warnings.push_back(Cat(source_, ": ", std::to_string(count), " ",
                                 skipped.tag, count == 1 ? " line" : " lines",
                                 " skipped (", skipped.reason, ")"));
    }
    out.graph = FactorGraph(std::move(factors_));
    InitializePoses(out);
    return out;
  }

 private:
  [[noreturn]] void Fail(const std::string& message) const {
    throw ParseError(source_, line_, message);
  }
  [[noreturn]] void FailAt(int line, const std::string& message) const {
    throw ParseError(source_, line, message);
  }

  void ParseLine(const Tokens& t) {
    const std::string_view tag = t[0];
    if (tag == "VERTEX_SE2" || tag == "VERTEX2") {
      ParseVertex(t);
    } else if (tag == "EDGE_SE2") {
      ParseG2oEdge(t);
    } else if (tag == "EDGE2") {
      ParseToroEdge(t);
    } else {
      for (std::size_t i = 0; i < kSkippedTags.size(); ++i) {
        if (tag == kSkippedTags[i].tag) {
          Skip(i);
          return;
        }
      }
      if (std::find(k3dTags.begin(), k3dTags.end(), tag) != k3dTags.end()) {
        Fail(Cat("tag '", tag,
                 "' belongs to a 3-D pose graph; only planar (SE(2)) pose "
                 "graphs are supported"));
      }
      std::string skippable;
      for (const SkippedTag& s : kSkippedTags) {
        skippable += Cat(skippable.empty() ? "" : ", ", s.tag);
      }
      Fail(Cat("unknown tag '", tag,
               "'; expected VERTEX_SE2 or EDGE_SE2 (g2o), VERTEX2 or EDGE2 "
               "(TORO), or a skipped tag (",
               skippable, ")"));
    }
  }

  void Skip(std::size_t tag_index) {
    for (auto& [index, count] : skipped_) {
      if (index == tag_index) {
        ++count;
        return;
      }
    }
    skipped_.emplace_back(tag_index, 1);
  }

  void CheckCount(const Tokens& t, std::size_t expected,
                  std::string_view layout) const {
    if (t.count != expected) {
      Fail(Cat(t[0], " needs ", std::to_string(expected - 1),
               " values after the tag (", layout, "), got ",
               std::to_string(t.count - 1)));
    }
  }

  Key ParseKey(std::string_view token, std::string_view what) const {
    return ParseKeyField(token, what, source_, line_);
  }

  double ParseNumber(std::string_view token, std::string_view what) const {
    return ParseNumberField(token, what, source_, line_);
  }

  void ParseVertex(const Tokens& t) {
    CheckCount(t, 5, "id x y theta");
    const Key key = ParseKey(t[1], "pose id");
    const double x = ParseNumber(t[2], "x");
    const double y = ParseNumber(t[3], "y");
    const double theta = ParseNumber(t[4], "theta");
    const auto [it, inserted] = vertex_line_.try_emplace(key, line_);
    if (!inserted) {
      Fail(Cat("duplicate vertex for pose ", std::to_string(key),
               " (first given on line ", std::to_string(it->second),
               "); each pose needs exactly one vertex"));
    }
    vertices_.emplace_back(key, SE2(x, y, theta));
  }

  // The keys and the measured motion, tokens 1..5 of both edge kinds.
  struct EdgeHead {
    Key i = 0;
    Key j = 0;
    SE2 z;
  };

  EdgeHead ParseEdgeHead(const Tokens& t) const {
    EdgeHead head;
    head.i = ParseKey(t[1], "first pose id");
    head.j = ParseKey(t[2], "second pose id");
    const double dx = ParseNumber(t[3], "dx");
    const double dy = ParseNumber(t[4], "dy");
    const double dtheta = ParseNumber(t[5], "dtheta");
    if (head.i == head.j) {
      Fail(Cat("edge from pose ", std::to_string(head.i),
               " to itself; an edge must join two different poses"));
    }
    head.z = SE2(dx, dy, dtheta);
    return head;
  }

  void ParseG2oEdge(const Tokens& t) {
    CheckCount(t, 12, "i j dx dy dtheta I11 I12 I13 I22 I23 I33");
    const EdgeHead head = ParseEdgeHead(t);
    static constexpr std::array<std::string_view, 6> kNames = {
        "I11", "I12", "I13", "I22", "I23", "I33"};
    std::array<double, 6> info{};
    for (std::size_t k = 0; k < 6; ++k) {
      info[k] = ParseNumber(t[6 + k], kNames[k]);
    }
    for (std::size_t k : {1, 2, 4}) {
      if (info[k] != 0.0) {
        Fail(Cat("information entry ", kNames[k], " = ", t[6 + k],
                 " is off-diagonal and non-zero; only diagonal noise is "
                 "supported"));
      }
    }
    Vector3 sigmas;
    int row = 0;
    for (std::size_t k : {0, 3, 5}) {
      if (info[k] <= 0.0) {
        Fail(Cat("information entry ", kNames[k], " = ", t[6 + k],
                 " must be > 0 (sigma = 1/sqrt(", kNames[k], "))"));
      }
      sigmas[row++] = 1.0 / std::sqrt(info[k]);
    }
    AddEdge(head, sigmas);
  }

  // EDGE2's six numbers are a covariance whose layout is detected from its
  // zeros (shared/data/README.md): TORO order [[v0 v1 v4] [v1 v2 v5]
  // [v4 v5 v3]] when v2 != 0, g2o order [[v0 v1 v2] [v1 v3 v4] [v2 v4 v5]]
  // otherwise.
  void ParseToroEdge(const Tokens& t) {
    CheckCount(t, 12, "i j dx dy dtheta and 6 covariance entries v0..v5");
    const EdgeHead head = ParseEdgeHead(t);
    static constexpr std::array<std::string_view, 6> kNames = {
        "v0", "v1", "v2", "v3", "v4", "v5"};
    std::array<double, 6> v{};
    for (std::size_t k = 0; k < 6; ++k) v[k] = ParseNumber(t[6 + k], kNames[k]);
    if (v[1] != 0.0) {
      Fail(Cat("covariance entry v1 = ", t[7],
               " is off-diagonal in both TORO and g2o order; only diagonal "
               "noise is supported"));
    }
    const bool toro = v[2] != 0.0;
    const std::string_view order =
        toro
            ? "TORO order [[v0 v1 v4] [v1 v2 v5] [v4 v5 v3]], chosen as v2 != 0"
            : "g2o order [[v0 v1 v2] [v1 v3 v4] [v2 v4 v5]], chosen as v2 == 0";
    const std::array<std::size_t, 2> off =
        toro ? std::array<std::size_t, 2>{4, 5}
             : std::array<std::size_t, 2>{2, 4};
    const std::array<std::size_t, 3> diag =
        toro ? std::array<std::size_t, 3>{0, 2, 3}
             : std::array<std::size_t, 3>{0, 3, 5};
    for (std::size_t k : off) {
      if (v[k] != 0.0) {
        Fail(Cat("covariance entry ", kNames[k], " = ", t[6 + k],
                 " is off-diagonal in ", order,
                 "; only diagonal noise is supported"));
      }
    }
    Vector3 sigmas;
    for (int row = 0; row < 3; ++row) {
      const std::size_t k = diag[static_cast<std::size_t>(row)];
      if (v[k] <= 0.0) {
        Fail(Cat("covariance entry ", kNames[k], " = ", t[6 + k],
                 " is a variance in ", order, " and must be > 0"));
      }
      sigmas[row] = std::sqrt(v[k]);
    }
    AddEdge(head, sigmas);
  }

  void AddEdge(const EdgeHead& head, const Vector3& sigmas) {
    if (std::string problem = DiagonalNoise::Validate(sigmas);
        !problem.empty()) {
      Fail(problem);
    }
    const DiagonalNoise noise(sigmas);
    const Key gap = head.i > head.j ? head.i - head.j : head.j - head.i;
    factors_.push_back(gap == 1
                           ? Factor::Odom(head.i, head.j, head.z, noise)
                           : Factor::Between(head.i, head.j, head.z, noise));
    edge_lines_.push_back(line_);
  }

  // Fills out.initial, ascending by key, from the vertices and by chaining
  // odometry edges into the poses that have none.
  void InitializePoses(PoseGraph& out) {
    const std::vector<Factor>& factors = out.graph.factors();
    std::vector<Key> keys;
    keys.reserve(vertices_.size() + 2 * factors.size());
    for (const auto& vertex : vertices_) keys.push_back(vertex.first);
    for (const Factor& f : factors) {
      keys.push_back(f.keys[0]);
      keys.push_back(f.keys[1]);
    }
    std::sort(keys.begin(), keys.end());
    keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
    const std::size_t n = keys.size();
    const auto index = [&keys](Key key) {
      return static_cast<std::size_t>(
          std::lower_bound(keys.begin(), keys.end(), key) - keys.begin());
    };

    std::vector<SE2> pose(n);
    std::vector<char> known(n, 0);
    for (const auto& [key, p] : vertices_) {
      const std::size_t k = index(key);
      pose[k] = p;
      known[k] = 1;
    }
    if (vertices_.empty() && n > 0) known[0] = 1;  // the origin

    // up[k]: the first odometry measurement of keys[k] + 1 from keys[k].
    std::vector<std::optional<SE2>> up(n);
    for (const Factor& f : factors) {
      if (f.type != FactorType::kOdom) continue;
      const Key low = std::min(f.keys[0], f.keys[1]);
      std::optional<SE2>& motion = up[index(low)];
      if (!motion) motion = f.keys[0] == low ? f.z : f.z.Inverse();
    }
    std::size_t chained = 0;
    const auto linked = [&](std::size_t k) {  // keys[k] -> keys[k + 1]
      return keys[k] + 1 == keys[k + 1] && up[k].has_value();
    };
    for (std::size_t k = 1; k < n; ++k) {
      if (!known[k] && known[k - 1] && linked(k - 1)) {
        pose[k] = pose[k - 1] * *up[k - 1];
        known[k] = 1;
        ++chained;
      }
    }
    for (std::size_t k = n > 0 ? n - 1 : 0; k-- > 0;) {
      if (!known[k] && known[k + 1] && linked(k)) {
        pose[k] = pose[k + 1] * up[k]->Inverse();
        known[k] = 1;
        ++chained;
      }
    }

    if (std::find(known.begin(), known.end(), 0) != known.end()) {
      for (std::size_t e = 0; e < factors.size(); ++e) {
        for (Key key : factors[e].keys) {
          if (known[index(key)]) continue;
          const std::string name = std::to_string(key);
          if (vertices_.empty()) {
            FailAt(edge_lines_[e],
                   Cat("pose ", name, " is not linked to pose ",
                       std::to_string(keys[0]),
                       " by a chain of odometry edges (|i - j| == 1), and "
                       "the input has no vertices to give it an initial "
                       "guess; add a VERTEX line for pose ",
                       name));
          }
          FailAt(edge_lines_[e],
                 Cat("pose ", name,
                     " has no vertex and cannot be initialized by chaining "
                     "odometry edges from a pose that has one; add a VERTEX "
                     "line for pose ",
                     name));
        }
      }
    }

    out.initial.Reserve(n);
    for (std::size_t k = 0; k < n; ++k) out.initial.Insert(keys[k], pose[k]);
    if (!vertices_.empty() && chained > 0) {
      out.warnings.push_back(
          Cat(source_, ": ", std::to_string(chained),
              chained == 1 ? " pose has" : " poses have",
              " no vertex and was initialized by chaining odometry edges"));
    }
  }

  std::string_view text_;
  const std::string& source_;
  int line_ = 0;
  std::vector<std::pair<Key, SE2>> vertices_;
  std::unordered_map<Key, int> vertex_line_;
  std::vector<Factor> factors_;
  std::vector<int> edge_lines_;  // the line of each factor
  // (index into kSkippedTags, lines skipped), in order of first appearance.
  std::vector<std::pair<std::size_t, std::size_t>> skipped_;
};

}  // namespace

PoseGraph ParsePoseGraph(std::istream& in, const std::string& source) {
  const std::string text = data_internal::ReadAll(in, source);
  return Parser(text, source).Run();
}

PoseGraph ReadPoseGraph(const std::string& path) {
  std::ifstream file = data_internal::OpenPoseGraph(path);
  return ParsePoseGraph(file, path);
}

void WriteG2o(const PoseGraph& graph, std::ostream& out) {
  for (std::size_t e = 0; e < graph.graph.size(); ++e) {
    const FactorType type = graph.graph[e].type;
    if (type != FactorType::kOdom && type != FactorType::kBetween) {
      throw InvalidArgumentError(
          Cat("WriteG2o: factor ", std::to_string(e), " is a ",
              FactorTypeName(type),
              " factor; g2o SE(2) files hold only odom and between factors"));
    }
  }
  std::string text;
  text.reserve(48 * graph.initial.size() + 96 * graph.graph.size());
  const std::vector<Key>& keys = graph.initial.keys();
  for (std::size_t s = 0; s < keys.size(); ++s) {
    const SE2& p = graph.initial.pose_at_slot(s);
    text += "VERTEX_SE2 ";
    AppendKey(text, keys[s]);
    for (double value : {p.x(), p.y(), p.theta()}) {
      text += ' ';
      AppendNumber(text, value);
    }
    text += '\n';
  }
  for (const Factor& f : graph.graph) {
    text += "EDGE_SE2 ";
    AppendKey(text, f.keys[0]);
    text += ' ';
    AppendKey(text, f.keys[1]);
    for (double value : {f.z.x(), f.z.y(), f.z.theta()}) {
      text += ' ';
      AppendNumber(text, value);
    }
    const DiagonalNoise::Sigmas& s = f.noise.sigmas();
    // Upper triangle I11 I12 I13 I22 I23 I33 of diag(1/σ²).
    const std::array<double, 6> info = {
        1.0 / (s[0] * s[0]), 0.0, 0.0,
        1.0 / (s[1] * s[1]), 0.0, 1.0 / (s[2] * s[2])};
    for (double value : info) {
      text += ' ';
      AppendNumber(text, value);
    }
    text += '\n';
  }
  out.write(text.data(), static_cast<std::streamsize>(text.size()));
  if (!out) throw IoError("WriteG2o: writing the pose graph failed");
}

void WriteG2oFile(const PoseGraph& graph, const std::string& path) {
  data_internal::WriteToFile(path,
                             [&](std::ostream& out) { WriteG2o(graph, out); });
}

}  // namespace sigmad
