#include "sigmad/data/pose_graph_io.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include "../testing/data_dir.h"
#include "../testing/parse_errors.h"
#include "sigmad/error.h"

namespace sigmad {
namespace {

#define SIGMAD_DATA_FILE(var, name) \
  const std::string var = testing::DataFile(name)

PoseGraph Parse(const std::string& text) {
  std::istringstream in(text);
  return ParsePoseGraph(in, "inline");
}

struct Counts {
  int odom = 0;
  int between = 0;
};

Counts CountTypes(const FactorGraph& graph) {
  Counts c;
  for (const Factor& f : graph) {
    const Key gap =
        f.keys[0] > f.keys[1] ? f.keys[0] - f.keys[1] : f.keys[1] - f.keys[0];
    if (f.type == FactorType::kOdom) {
      ++c.odom;
      EXPECT_EQ(gap, 1u);
    } else {
      EXPECT_EQ(f.type, FactorType::kBetween);
      EXPECT_NE(gap, 1u);
      ++c.between;
    }
  }
  return c;
}

void ExpectPoseNear(const SE2& a, const SE2& b, double tol) {
  EXPECT_NEAR(a.x(), b.x(), tol);
  EXPECT_NEAR(a.y(), b.y(), tol);
  EXPECT_NEAR(WrapAngle(a.theta() - b.theta()), 0.0, tol);
}

void ExpectSigmas(const Factor& f, double s0, double s1, double s2) {
  EXPECT_EQ(f.noise.dim(), 3);
  EXPECT_NEAR(f.noise.sigmas()[0], s0, 1e-12 * s0);
  EXPECT_NEAR(f.noise.sigmas()[1], s1, 1e-12 * s1);
  EXPECT_NEAR(f.noise.sigmas()[2], s2, 1e-12 * s2);
}

void ExpectAscendingKeys(const Values& values) {
  EXPECT_TRUE(std::is_sorted(values.keys().begin(), values.keys().end()));
}

// Every key a factor touches has an initial value.
void ExpectEveryKeyInitialized(const PoseGraph& g) {
  for (Key key : g.graph.Keys()) {
    EXPECT_TRUE(g.initial.Contains(key)) << "pose " << key;
  }
}

// Parsing `text` throws a ParseError on `line` whose message contains
// "inline:<line>:" and `fragment`.
void ExpectParseError(const std::string& text, int line,
                      const std::string& fragment) {
  testing::ExpectParseErrorOn([](const std::string& t) { return Parse(t); },
                              text, line, fragment);
}

// ---------------------------------------------------------------------------
// The shared data files.

TEST(PoseGraphFiles, NoisyToyGraph) {
  SIGMAD_DATA_FILE(path, "noisyToyGraph.txt");
  const PoseGraph g = ReadPoseGraph(path);
  EXPECT_EQ(g.initial.size(), 4u);
  EXPECT_EQ(g.graph.size(), 5u);
  EXPECT_TRUE(g.warnings.empty());
  ExpectAscendingKeys(g.initial);
  ExpectEveryKeyInitialized(g);
  const Counts c = CountTypes(g.graph);
  EXPECT_EQ(c.odom + c.between, 5);
  EXPECT_GE(c.between, 1);  // the loop
  for (const Factor& f : g.graph) ExpectSigmas(f, 1.0, 1.0, 1.0);
  ExpectPoseNear(g.initial.At(1), SE2(0.774115, 1.183389, 1.576173), 1e-12);
  ExpectPoseNear(g.graph[0].z, SE2(0.774115, 1.183389, 1.576173), 1e-12);
}

TEST(PoseGraphFiles, Pose2Example) {
  SIGMAD_DATA_FILE(path, "pose2example.txt");
  const PoseGraph g = ReadPoseGraph(path);
  EXPECT_EQ(g.initial.size(), 11u);
  EXPECT_EQ(g.graph.size(), 12u);
  EXPECT_TRUE(g.warnings.empty());
  ExpectAscendingKeys(g.initial);
  const Counts c = CountTypes(g.graph);
  EXPECT_EQ(c.odom, 10);
  EXPECT_EQ(c.between, 2);
  // The last two edges are the loop closures 5-9 and 3-10.
  EXPECT_EQ(g.graph[10].type, FactorType::kBetween);
  EXPECT_EQ(g.graph[10].keys, (std::array<Key, 2>{5, 9}));
  EXPECT_EQ(g.graph[11].keys, (std::array<Key, 2>{3, 10}));
  for (const Factor& f : g.graph) {
    ExpectSigmas(f, 1.0 / std::sqrt(44.721360), 1.0 / std::sqrt(44.721360),
                 1.0 / std::sqrt(30.901699));
  }
}

TEST(PoseGraphFiles, ExampleGraphSkipsBearingRangeWithOneWarning) {
  SIGMAD_DATA_FILE(path, "example.graph");
  const PoseGraph g = ReadPoseGraph(path);
  EXPECT_EQ(g.initial.size(), 95u);
  EXPECT_EQ(g.graph.size(), 94u);
  ASSERT_EQ(g.warnings.size(), 1u);
  EXPECT_EQ(g.warnings[0],
            path + ": 422 BR lines skipped (landmarks are not supported)");
  ExpectAscendingKeys(g.initial);
  const Counts c = CountTypes(g.graph);
  EXPECT_EQ(c.odom, 94);
  EXPECT_EQ(c.between, 0);
  // "1 0 1 1 0 0" is the identity in TORO order.
  for (const Factor& f : g.graph) ExpectSigmas(f, 1.0, 1.0, 1.0);
  ExpectPoseNear(g.initial.At(0),
                 SE2(-0.13824042322, 0.342115061624, -0.21557075232), 1e-12);
}

TEST(PoseGraphFiles, W100) {
  SIGMAD_DATA_FILE(path, "w100.graph");
  const PoseGraph g = ReadPoseGraph(path);
  EXPECT_EQ(g.initial.size(), 100u);
  EXPECT_EQ(g.graph.size(), 300u);
  ASSERT_EQ(g.warnings.size(), 1u);
  EXPECT_EQ(g.warnings[0].rfind(path + ": 40 EQUIV lines skipped (", 0), 0u)
      << g.warnings[0];
  ExpectAscendingKeys(g.initial);
  ExpectEveryKeyInitialized(g);
  const Counts c = CountTypes(g.graph);
  EXPECT_EQ(c.odom, 99);
  EXPECT_EQ(c.between, 201);
  for (const Factor& f : g.graph) ExpectSigmas(f, 1.0, 1.0, 1.0);
  // "EDGE2 1 0 ...": measures pose 0 from pose 1.
  EXPECT_EQ(g.graph[0].keys, (std::array<Key, 2>{1, 0}));
  EXPECT_EQ(g.graph[0].type, FactorType::kOdom);
  ExpectPoseNear(g.initial.At(1), SE2(0.995595, 0.0837204, 0.0146728), 1e-12);
}

TEST(PoseGraphFiles, W20000ChainsOdometryIntoTheInitialGuess) {
  SIGMAD_DATA_FILE(path, "w20000.txt");
  const PoseGraph g = ReadPoseGraph(path);
  EXPECT_EQ(g.graph.size(), 26831u);
  EXPECT_TRUE(g.warnings.empty());
  const Counts c = CountTypes(g.graph);
  EXPECT_EQ(c.between, 6771);
  EXPECT_EQ(c.odom, 26831 - 6771);
  const std::vector<Key> keys = g.graph.Keys();
  EXPECT_EQ(keys.size(), 20061u);
  EXPECT_EQ(g.initial.keys(), keys);  // every key, ascending
  // Covariance diag(3.16228, 3.16228, 5) in g2o order.
  for (const Factor& f : g.graph) {
    ExpectSigmas(f, std::sqrt(3.16228), std::sqrt(3.16228), std::sqrt(5.0));
  }
  // The chain starts at the origin and each pose composes the previous one
  // with its odometry measurement.
  ExpectPoseNear(g.initial.At(keys.front()), SE2(), 0.0);
  for (const Factor& f : g.graph) {
    if (f.type != FactorType::kOdom) continue;
    const SE2 predicted = g.initial.At(f.keys[0]) * f.z;
    ExpectPoseNear(g.initial.At(f.keys[1]), predicted, 1e-6);
  }
}

TEST(PoseGraphFiles, MissingFileIsAnIoError) {
  EXPECT_THROW(ReadPoseGraph("/nonexistent/dir/graph.g2o"), IoError);
  EXPECT_THROW(ReadPoseGraph(::testing::TempDir()), IoError);
}

// ---------------------------------------------------------------------------
// Inline inputs.

TEST(ParsePoseGraph, EmptyInputIsAnEmptyGraph) {
  const PoseGraph g = Parse("");
  EXPECT_TRUE(g.initial.empty());
  EXPECT_TRUE(g.graph.empty());
  EXPECT_TRUE(g.warnings.empty());
}

TEST(ParsePoseGraph, SkipsCommentsBlankLinesAndCarriageReturns) {
  const PoseGraph g = Parse(
      "# a comment\r\n"
      "\r\n"
      "   \t\n"
      "VERTEX_SE2 0 0 0 0\r\n"
      "  # indented comment\n"
      "VERTEX_SE2 1 1 0 0\r\n"
      "EDGE_SE2 0 1 1 0 0 1 0 0 1 0 1");  // no final newline
  EXPECT_EQ(g.initial.size(), 2u);
  EXPECT_EQ(g.graph.size(), 1u);
  // Line numbers count the skipped lines.
  ExpectParseError("# c\n\nVERTEX_SE2 0 0 0\n", 3, "VERTEX_SE2 needs 4");
}

TEST(ParsePoseGraph, G2oInformationBecomesSigmas) {
  const PoseGraph g = Parse(
      "VERTEX_SE2 0 0 0 0\n"
      "VERTEX_SE2 1 1 2 0.5\n"
      "VERTEX_SE2 2 0 0 0\n"
      "EDGE_SE2 0 1 1 2 0.5 4 0 0 25 0 100\n"
      "EDGE_SE2 2 0 3 0 -0.25 1 -0 0 1 0 0.25\n");
  ASSERT_EQ(g.graph.size(), 2u);
  const Factor& odom = g.graph[0];
  EXPECT_EQ(odom.type, FactorType::kOdom);
  EXPECT_EQ(odom.keys, (std::array<Key, 2>{0, 1}));
  ExpectPoseNear(odom.z, SE2(1, 2, 0.5), 1e-15);
  ExpectSigmas(odom, 0.5, 0.2, 0.1);
  const Factor& loop = g.graph[1];
  EXPECT_EQ(loop.type, FactorType::kBetween);
  EXPECT_EQ(loop.keys, (std::array<Key, 2>{2, 0}));
  ExpectSigmas(loop, 1.0, 1.0, 2.0);
  ExpectPoseNear(g.initial.At(1), SE2(1, 2, 0.5), 1e-15);
}

TEST(ParsePoseGraph, Edge2CovarianceOrderIsDetected) {
  // TORO order [[v0 v1 v4] [v1 v2 v5] [v4 v5 v3]]: v2 != 0.
  const PoseGraph toro = Parse("EDGE2 0 1 1 0 0 4 0 9 16 0 0\n");
  ExpectSigmas(toro.graph[0], 2.0, 3.0, 4.0);
  // g2o order [[v0 v1 v2] [v1 v3 v4] [v2 v4 v5]]: v2 == 0.
  const PoseGraph g2o = Parse("EDGE2 0 1 1 0 0 4 0 0 9 0 16\n");
  ExpectSigmas(g2o.graph[0], 2.0, 3.0, 4.0);
}

TEST(ParsePoseGraph, FormatsMayBeMixed) {
  const PoseGraph g = Parse(
      "VERTEX2 0 0 0 0\n"
      "VERTEX_SE2 1 1 0 0\n"
      "VERTEX2 2 2 0 0\n"
      "EDGE2 0 1 1 0 0 1 0 1 1 0 0\n"
      "EDGE_SE2 1 2 1 0 0 1 0 0 1 0 1\n"
      "EDGE2 0 2 2 0 0 1 0 1 1 0 0\n");
  EXPECT_EQ(g.initial.size(), 3u);
  const Counts c = CountTypes(g.graph);
  EXPECT_EQ(c.odom, 2);
  EXPECT_EQ(c.between, 1);
}

TEST(ParsePoseGraph, ValuesAreAscendingWhateverTheVertexOrder) {
  const PoseGraph g = Parse(
      "VERTEX_SE2 7 7 0 0\n"
      "VERTEX_SE2 2 2 0 0\n"
      "VERTEX_SE2 5 5 0 0\n"
      "EDGE_SE2 7 2 0 0 0 1 0 0 1 0 1\n");
  EXPECT_EQ(g.initial.keys(), (std::vector<Key>{2, 5, 7}));  // 5: no edge
  EXPECT_DOUBLE_EQ(g.initial.At(5).x(), 5.0);
}

TEST(ParsePoseGraph, UnsupportedTagsAreSkippedWithOneWarningPerTag) {
  const PoseGraph g = Parse(
      "VERTEX_SE2 0 0 0 0\n"
      "BR 0 144 0.18 9.1 0.0349 0.1\n"
      "VERTEX_XY 100 1 2\n"
      "BR 0 145 0.18 9.1 0.0349 0.1\n"
      "EDGE_SE2_XY 0 100 1 2 1 0 1\n"
      "LANDMARK 7 1 2\n"
      "FIX 0\n"
      "BR 0 146 0.18 9.1 0.0349 0.1\n");
  EXPECT_EQ(g.initial.size(), 1u);
  EXPECT_TRUE(g.graph.empty());
  ASSERT_EQ(g.warnings.size(), 5u);
  EXPECT_EQ(g.warnings[0],
            "inline: 3 BR lines skipped (landmarks are not supported)");
  EXPECT_EQ(g.warnings[1],
            "inline: 1 VERTEX_XY line skipped (landmarks are not supported)");
  EXPECT_NE(g.warnings[2].find("1 EDGE_SE2_XY line skipped"),
            std::string::npos);
  EXPECT_NE(g.warnings[3].find("1 LANDMARK line skipped"), std::string::npos);
  EXPECT_NE(g.warnings[4].find("1 FIX line skipped"), std::string::npos);
}

// ---------------------------------------------------------------------------
// Initial guesses for poses without vertices.

TEST(ParsePoseGraph, NoVerticesChainsFromTheSmallestKeyAtTheOrigin) {
  const SE2 z34(1.0, 0.5, 0.3);
  const SE2 z54(-0.7, 0.2, -1.1);  // from the larger id to the smaller
  const SE2 z56(0.4, -0.9, 2.5);
  const PoseGraph g = Parse(
      "EDGE2 5 6 0.4 -0.9 2.5 1 0 1 1 0 0\n"
      "EDGE2 3 4 1.0 0.5 0.3 1 0 1 1 0 0\n"
      "EDGE2 5 4 -0.7 0.2 -1.1 1 0 1 1 0 0\n"
      "EDGE2 6 3 9 9 9 1 0 1 1 0 0\n");  // a loop closure, not chained
  EXPECT_TRUE(g.warnings.empty());
  ASSERT_EQ(g.initial.keys(), (std::vector<Key>{3, 4, 5, 6}));
  const SE2 x3;
  const SE2 x4 = x3 * z34;
  const SE2 x5 = x4 * z54.Inverse();
  const SE2 x6 = x5 * z56;
  ExpectPoseNear(g.initial.At(3), x3, 0.0);
  ExpectPoseNear(g.initial.At(4), x4, 1e-14);
  ExpectPoseNear(g.initial.At(5), x5, 1e-14);
  ExpectPoseNear(g.initial.At(6), x6, 1e-14);
}

TEST(ParsePoseGraph, MissingVerticesAreChainedFromNeighboursBothWays) {
  const SE2 x2(1.0, 2.0, 0.5);
  const SE2 z12(0.3, -0.4, 0.2);
  const SE2 z01(1.5, 0.1, -0.6);
  const SE2 z32(-1.0, 0.2, 0.9);
  const PoseGraph g = Parse(
      "VERTEX_SE2 2 1.0 2.0 0.5\n"
      "EDGE_SE2 1 2 0.3 -0.4 0.2 1 0 0 1 0 1\n"
      "EDGE_SE2 0 1 1.5 0.1 -0.6 1 0 0 1 0 1\n"
      "EDGE_SE2 3 2 -1.0 0.2 0.9 1 0 0 1 0 1\n");
  ASSERT_EQ(g.initial.keys(), (std::vector<Key>{0, 1, 2, 3}));
  const SE2 x1 = x2 * z12.Inverse();
  const SE2 x0 = x1 * z01.Inverse();
  const SE2 x3 = x2 * z32.Inverse();
  ExpectPoseNear(g.initial.At(0), x0, 1e-14);
  ExpectPoseNear(g.initial.At(1), x1, 1e-14);
  ExpectPoseNear(g.initial.At(2), x2, 1e-15);
  ExpectPoseNear(g.initial.At(3), x3, 1e-14);
  ASSERT_EQ(g.warnings.size(), 1u);
  EXPECT_NE(g.warnings[0].find("3 poses have no vertex"), std::string::npos);
}

TEST(ParsePoseGraph, UnchainablePoseIsAnErrorNamingIt) {
  ExpectParseError(
      "VERTEX_SE2 0 0 0 0\n"
      "VERTEX_SE2 1 1 0 0\n"
      "EDGE_SE2 0 1 1 0 0 1 0 0 1 0 1\n"
      "EDGE_SE2 1 5 1 0 0 1 0 0 1 0 1\n",
      4, "pose 5 has no vertex");
  ExpectParseError(
      "EDGE2 0 1 1 0 0 1 0 1 1 0 0\n"
      "EDGE2 1 2 1 0 0 1 0 1 1 0 0\n"
      "EDGE2 7 8 1 0 0 1 0 1 1 0 0\n",
      3, "pose 7 is not linked to pose 0");
}

// ---------------------------------------------------------------------------
// Malformed lines: each error names its line.

TEST(ParsePoseGraph, WrongTokenCounts) {
  const std::string v = "VERTEX_SE2 0 0 0 0\n";
  ExpectParseError(v + "VERTEX_SE2 1 0 0\n", 2,
                   "VERTEX_SE2 needs 4 values after the tag (id x y theta), "
                   "got 3");
  ExpectParseError(v + "VERTEX2 1 0 0 0 0\n", 2, "VERTEX2 needs 4 values");
  ExpectParseError(v + "EDGE_SE2 0 1 1 0 0 1 0 0 1 0\n", 2,
                   "EDGE_SE2 needs 11 values after the tag (i j dx dy dtheta "
                   "I11 I12 I13 I22 I23 I33), got 10");
  ExpectParseError(v + "EDGE2 0 1 1 0 0 1 0 1 1 0 0 7\n", 2,
                   "EDGE2 needs 11 values");
  ExpectParseError("EDGE2\n", 1, "got 0");
}

TEST(ParsePoseGraph, NonNumericAndNonFiniteTokens) {
  ExpectParseError("VERTEX_SE2 0 abc 0 0\n", 1, "x 'abc' is not a number");
  ExpectParseError("VERTEX_SE2 0 0 1.5x 0\n", 1, "y '1.5x' is not a number");
  ExpectParseError("VERTEX_SE2 0 0 0 nan\n", 1, "theta is 'nan'");
  ExpectParseError("VERTEX_SE2 1.5 0 0 0\n", 1,
                   "pose id '1.5' is not a non-negative integer");
  ExpectParseError("VERTEX_SE2 -1 0 0 0\n", 1,
                   "pose id '-1' is not a non-negative integer");
  ExpectParseError("EDGE_SE2 0 x 1 0 0 1 0 0 1 0 1\n", 1, "second pose id 'x'");
  ExpectParseError("EDGE_SE2 0 1 1 inf 0 1 0 0 1 0 1\n", 1, "dy is 'inf'");
  ExpectParseError("EDGE_SE2 0 1 1 0 0 1 0 0 1e999 0 1\n", 1,
                   "I22 '1e999' is out of the range");
  ExpectParseError("EDGE2 0 1 1 0 0 1 0 1 -nan 0 0\n", 1, "v3 is '-nan'");
}

TEST(ParsePoseGraph, G2oInformationMustBeDiagonalAndPositive) {
  ExpectParseError("EDGE_SE2 0 1 1 0 0 1 0.5 0 1 0 1\n", 1,
                   "information entry I12 = 0.5 is off-diagonal");
  ExpectParseError("EDGE_SE2 0 1 1 0 0 1 0 -2 1 0 1\n", 1,
                   "information entry I13 = -2 is off-diagonal");
  ExpectParseError("EDGE_SE2 0 1 1 0 0 1 0 0 1 1e-9 1\n", 1,
                   "information entry I23 = 1e-9 is off-diagonal");
  ExpectParseError("EDGE_SE2 0 1 1 0 0 0 0 0 1 0 1\n", 1,
                   "information entry I11 = 0 must be > 0");
  ExpectParseError("EDGE_SE2 0 1 1 0 0 1 0 0 -1 0 1\n", 1,
                   "information entry I22 = -1 must be > 0");
}

TEST(ParsePoseGraph, Edge2CovarianceMustBeDiagonalAndPositive) {
  ExpectParseError("EDGE2 0 1 1 0 0 1 0.1 1 1 0 0\n", 1,
                   "covariance entry v1 = 0.1 is off-diagonal in both");
  ExpectParseError("EDGE2 0 1 1 0 0 1 0 1 1 0.2 0\n", 1,
                   "covariance entry v4 = 0.2 is off-diagonal in TORO order");
  ExpectParseError("EDGE2 0 1 1 0 0 1 0 1 1 0 0.3\n", 1,
                   "covariance entry v5 = 0.3 is off-diagonal in TORO order");
  ExpectParseError("EDGE2 0 1 1 0 0 1 0 0 1 0.2 1\n", 1,
                   "covariance entry v4 = 0.2 is off-diagonal in g2o order");
  ExpectParseError("EDGE2 0 1 1 0 0 1 0 0 1 0 0\n", 1,
                   "covariance entry v5 = 0 is a variance in g2o order");
  ExpectParseError("EDGE2 0 1 1 0 0 1 0 1 -1 0 0\n", 1,
                   "covariance entry v3 = -1 is a variance in TORO order");
  ExpectParseError("EDGE2 0 1 1 0 0 0 0 1 1 0 0\n", 1,
                   "covariance entry v0 = 0 is a variance");
}

TEST(ParsePoseGraph, DuplicateVertexSelfEdgeAndUnknownTags) {
  ExpectParseError(
      "VERTEX_SE2 0 0 0 0\n"
      "VERTEX_SE2 1 0 0 0\n"
      "VERTEX2 0 1 1 1\n",
      3, "duplicate vertex for pose 0 (first given on line 1)");
  ExpectParseError("VERTEX_SE2 0 0 0 0\nEDGE_SE2 3 3 1 0 0 1 0 0 1 0 1\n", 2,
                   "edge from pose 3 to itself");
  ExpectParseError("EDGE2 4 4 1 0 0 1 0 1 1 0 0\n", 1,
                   "edge from pose 4 to itself");
  ExpectParseError("VERTEX_SE2 0 0 0 0\nFOO 1 2 3\n", 2,
                   "unknown tag 'FOO'; expected VERTEX_SE2");
  ExpectParseError("vertex_se2 0 0 0 0\n", 1, "unknown tag 'vertex_se2'");
  ExpectParseError("VERTEX_SE3:QUAT 0 0 0 0 0 0 0 1\n", 1,
                   "only planar (SE(2)) pose graphs are supported");
}

// ---------------------------------------------------------------------------
// Writing.

void ExpectSameGraph(const PoseGraph& a, const PoseGraph& b) {
  ASSERT_EQ(a.initial.keys(), b.initial.keys());
  for (Key key : a.initial.keys()) {
    ExpectPoseNear(a.initial.At(key), b.initial.At(key), 1e-15);
  }
  ASSERT_EQ(a.graph.size(), b.graph.size());
  for (std::size_t e = 0; e < a.graph.size(); ++e) {
    SCOPED_TRACE(e);
    const Factor& fa = a.graph[e];
    const Factor& fb = b.graph[e];
    EXPECT_EQ(fa.type, fb.type);
    EXPECT_EQ(fa.keys, fb.keys);
    ExpectPoseNear(fa.z, fb.z, 1e-15);
    const Vector3 sa = fa.noise.sigmas().head<3>();
    ExpectSigmas(fb, sa[0], sa[1], sa[2]);
  }
}

TEST(WriteG2o, RoundTripsThroughParse) {
  PoseGraph g;
  g.initial.Insert(0, SE2(0, 0, 0));
  g.initial.Insert(1, SE2(1.0 / 3.0, -2e-7, 3.1));
  g.initial.Insert(2, SE2(-123456.789, 0.1, -3.14159));
  g.initial.Insert(3, SE2(5, 5, 1e-12));
  Eigen::VectorXd s(3);
  s << 0.1, 2.5, 1.0 / 7.0;
  const DiagonalNoise noise(s);
  g.graph.Add(Factor::Odom(0, 1, SE2(0.3, 0.7, -0.2), noise));
  g.graph.Add(Factor::Odom(2, 1, SE2(-1.1, 0.0, 2.9), noise));
  g.graph.Add(Factor::Odom(2, 3, SE2(4, 4, 0.01), DiagonalNoise()));
  g.graph.Add(Factor::Between(3, 0, SE2(1e-9, 1e9, -1.0), noise));
  std::ostringstream out;
  WriteG2o(g, out);
  const std::string text = out.str();
  EXPECT_EQ(text.rfind("VERTEX_SE2 0 0 0 0\n", 0), 0u) << text;
  EXPECT_NE(text.find("EDGE_SE2 2 3 4 4 0.01 1 0 0 1 0 1\n"), std::string::npos)
      << text;
  const PoseGraph back = Parse(text);
  EXPECT_TRUE(back.warnings.empty());
  ExpectSameGraph(g, back);
}

TEST(WriteG2o, RoundTripsTheDataFiles) {
  for (const char* name : {"pose2example.txt", "example.graph", "w100.graph"}) {
    SIGMAD_DATA_FILE(path, name);
    SCOPED_TRACE(name);
    const PoseGraph g = ReadPoseGraph(path);
    std::ostringstream out;
    WriteG2o(g, out);
    ExpectSameGraph(g, Parse(out.str()));
  }
}

TEST(WriteG2o, FileRoundTrip) {
  PoseGraph g = Parse(
      "VERTEX_SE2 0 0 0 0\n"
      "VERTEX_SE2 1 1 0 0.5\n"
      "EDGE_SE2 0 1 1 0 0.5 4 0 0 4 0 9\n");
  const std::string path =
      (std::filesystem::path(::testing::TempDir()) / "pose_graph_io_test.g2o")
          .string();
  WriteG2oFile(g, path);
  ExpectSameGraph(g, ReadPoseGraph(path));
  std::filesystem::remove(path);
  EXPECT_THROW(WriteG2oFile(g, "/nonexistent/dir/out.g2o"), IoError);
}

TEST(WriteG2o, RejectsFactorsG2oCannotHold) {
  PoseGraph g;
  g.initial.Insert(0, SE2());
  g.graph.Add(Factor::Prior(0, SE2(), DiagonalNoise()));
  std::ostringstream out;
  EXPECT_THROW(WriteG2o(g, out), InvalidArgumentError);
  EXPECT_TRUE(out.str().empty());  // nothing partial
}

}  // namespace
}  // namespace sigmad
