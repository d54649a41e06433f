// Reading and writing planar pose graphs in the public text formats: g2o
// (VERTEX_SE2 / EDGE_SE2, information matrix) and TORO-style (VERTEX2 /
// EDGE2, covariance with the automatic order detection described in
// shared/data/README.md). The format is detected per line by its tag, so a
// file may mix both.
//
// An edge "i j dx dy dθ ..." measures pose j from pose i. It becomes
// Factor::Odom(i, j, SE2(dx, dy, dθ), noise) when |i − j| == 1 and
// Factor::Between(...) (a loop closure) otherwise. Noise is diagonal: g2o
// gives σ = 1/√I_kk, EDGE2 gives σ = √C_kk; any non-zero off-diagonal entry
// is rejected.
#pragma once

#include <iosfwd>
#include <string>
#include <vector>

#include "sigmad/graph/factor_graph.h"
#include "sigmad/graph/values.h"

namespace sigmad {

struct PoseGraph {
  // The file's vertices, ascending by key. Poses that no vertex names are
  // initialized by chaining odometry edges from a neighbouring pose (from
  // the origin at the smallest key when the file has no vertices at all).
  Values initial;
  // One factor per edge, in file order.
  FactorGraph graph;
  // One line per skipped tag, e.g.
  // "example.graph: 422 BR lines skipped (landmarks are not supported)".
  std::vector<std::string> warnings;
};

// Parses a pose graph. Blank lines and lines starting with '#' are skipped;
// lines of known but unsupported tags (BR, VERTEX_XY, EDGE_SE2_XY,
// EDGE_BEARING_SE2_XY, LANDMARK, FIX, EQUIV) are skipped with one warning per
// tag. Throws ParseError(source, line, ...) on a malformed line (token count,
// non-numeric or non-finite token, off-diagonal or non-positive noise entry,
// duplicate vertex, edge from a pose to itself, unknown tag) and on a pose
// that has no vertex and cannot be chained. `source` names the input in
// messages and warnings.
PoseGraph ParsePoseGraph(std::istream& in, const std::string& source);

// ParsePoseGraph on a file, with the path as the source. Throws IoError if
// the file cannot be opened or read.
PoseGraph ReadPoseGraph(const std::string& path);

// Writes VERTEX_SE2 lines for graph.initial (in its order) and one EDGE_SE2
// line per factor with information diag(1/σ²), numbers in their shortest
// exact form, so that ParsePoseGraph reads back the same graph. Only odom
// and between factors can be written (InvalidArgumentError otherwise); on
// reading back, the kind follows from the keys again (|i − j| == 1 is odom).
void WriteG2o(const PoseGraph& graph, std::ostream& out);

// WriteG2o to a file; throws IoError if it cannot be written.
void WriteG2oFile(const PoseGraph& graph, const std::string& path);

}  // namespace sigmad
