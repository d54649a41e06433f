// The compact form of a session.update in the store: what the JSON parse of
// the request gave comes back from it bit for bit, and bytes that are not
// one are refused with ParseError.
#include "compact_update.h"

#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <random>
#include <string>

#include "sigmad/error.h"
#include "stored_record.h"

namespace sigmad::server {
namespace {

using nlohmann::json;

// Every factor type, with and without sigmas, features, a late factor, a
// guess, ground truth and a time, negative zeros and angles at ±π.
json EveryKindOfUpdate() {
  return {
      {"session", "s-7"},
      {"poses",
       {{{"key", 4}, {"guess", {1.5, -0.0, 3.141592653589793}}},
        {{"key", 5},
         {"gt", {-2.25, 1e-300, -3.141592653589793}},
         {"guess", {0.1, 0.2, 0.30000000000000004}},
         {"t", 1712.0625}}}},
      {"factors",
       {{{"type", "odom"}, {"keys", {3, 4}}, {"z", {1.0, 0.01, -0.2}}},
        {{"type", "between"},
         {"keys", {5, 1}},
         {"z", {-4.0, 2.5, 1.1}},
         {"sigmas", {0.5, 0.25, 0.125}}},
        {{"type", "gps"},
         {"keys", {4}},
         {"z", {10.0, -3.0, 0.7}},
         {"features", {{"hdop", 1.3}, {"dt", 0.2}}}},
        {{"type", "gps_xy"},
         {"keys", {5}},
         {"z", {7.0, 8.0}},
         {"sigmas", {2.0, 3.0}}},
        {{"type", "prior"}, {"keys", {0}}, {"z", {0.0, 0.0, 0.0}}},
        {{"type", "range"}, {"keys", {5}}, {"beacon", 3}, {"z", 12.5}},
        {{"type", "heading"}, {"keys", {2}}, {"z", -1.25}, {"sigmas", {0.05}}},
        {{"type", "bearing_range"},
         {"keys", {5}},
         {"beacon", 9},
         {"z", {-0.75, 6.5}},
         {"features", {{"robot", 3}}}},
        {{"type", "bearing_range"},
         {"keys", {5, 2}},
         {"z", {2.5, 0.0}},
         {"sigmas", {0.1, 0.2}}}}}};
}

TEST(CompactUpdateTest, EveryFieldComesBackBitForBit) {
  const SessionUpdateParams parsed =
      ParseSessionUpdateParams(EveryKindOfUpdate());
  const std::optional<std::string> bytes = EncodeCompactUpdate(parsed);
  ASSERT_TRUE(bytes.has_value());
  EXPECT_TRUE(IsCompactUpdate(*bytes));
  const SessionUpdateParams back = DecodeCompactUpdate(*bytes);
  EXPECT_TRUE(SameUpdate(back, parsed));
  ASSERT_EQ(back.factors.size(), 9u);
  EXPECT_EQ(back.factors[7].factor.arity(), 1);
  EXPECT_EQ(back.factors[7].factor.beacon, 9);
  EXPECT_EQ(back.factors[7].factor.z_xy, Vector2(-0.75, 6.5));
  EXPECT_EQ(back.factors[7].factor.features.Get("robot"), 3.0);
  EXPECT_EQ(back.factors[8].factor.arity(), 2);
  EXPECT_EQ(back.factors[8].factor.keys[1], 2u);
  EXPECT_EQ(back.factors[2].factor.features.Get("hdop"), 1.3);
  EXPECT_TRUE(back.factors[1].has_sigmas);
  EXPECT_FALSE(back.factors[0].has_sigmas);
  EXPECT_EQ(back.factors[5].factor.beacon, 3);
  EXPECT_TRUE(std::signbit(back.poses[0].guess->y()));
  EXPECT_FALSE(back.poses[0].t.has_value());
  EXPECT_EQ(back.poses[1].t, 1712.0625);
}

// An se3 session's update: every 3D type, pose3 guesses and ground truth
// as given (a quaternion a little off unit length too).
json Every3dUpdate() {
  const double h = std::sqrt(0.5);
  return {{"session", "s-9"},
          {"poses",
           {{{"key", 2}, {"guess", {1.5, -0.0, 2.0, 1.0000004, 0, 0, 0}}},
            {{"key", 3},
             {"gt", {-2.25, 1e-300, 7.0, h, h, 0, 0}},
             {"guess", {0.1, 0.2, 0.3, 0.5, 0.5, -0.5, 0.5}},
             {"t", 3.5}}}},
          {"factors",
           {{{"type", "odom3"},
             {"keys", {1, 2}},
             {"z",
              {1.0, 0.01, -0.2, 0.9950041652780258, 0.0, 0.0,
               0.09983341664682815}}},
            {{"type", "between3"},
             {"keys", {3, 0}},
             {"z", {-4.0, 2.5, 1.1, 0.2, 0.4, -0.4, 0.8}},
             {"sigmas", {0.5, 0.25, 0.125, 0.01, 0.02, 0.03}}},
            {{"type", "gps3"},
             {"keys", {2}},
             {"z", {10.0, -3.0, 0.7, -0.1, 0.7, 0.7, 0.1}},
             {"features", {{"hdop", 1.3}}}},
            {{"type", "prior3"}, {"keys", {0}}, {"z", {0, 0, 0, 1, 0, 0, 0}}},
            {{"type", "gps_xyz"},
             {"keys", {3}},
             {"z", {7.0, 8.0, -9.5}},
             {"sigmas", {2.0, 3.0, 4.0}}},
            {{"type", "altitude"}, {"keys", {3}}, {"z", 120.25}},
            {{"type", "gravity"}, {"keys", {2}}, {"z", {0.1, -0.2, 9.7}}},
            {{"type", "range"}, {"keys", {3}}, {"beacon", 4}, {"z", 12.5}}}}};
}

TEST(CompactUpdateTest, An3dUpdateIsARecordOfItsOwnKindBitForBit) {
  const SessionUpdateParams parsed =
      ParseSessionUpdateParams(Every3dUpdate(), Space::kSe3);
  const std::optional<std::string> bytes = EncodeCompactUpdate(parsed);
  ASSERT_TRUE(bytes.has_value());
  EXPECT_EQ(bytes->front(), kCompactUpdate3Tag);
  EXPECT_TRUE(IsCompactUpdate(*bytes));
  const SessionUpdateParams back = DecodeCompactUpdate(*bytes);
  EXPECT_TRUE(SameUpdate(back, parsed));
  EXPECT_EQ((*back.poses[0].guess3)[3], 1.0000004);  // as given
  EXPECT_FALSE(back.poses[0].guess.has_value());
  EXPECT_TRUE(back.poses[1].gt3.has_value());
  EXPECT_EQ(back.factors[1].factor.noise.dim(), 6);
  EXPECT_EQ(back.factors[1].factor.noise.sigmas()[5], 0.03);
  EXPECT_EQ(back.factors[6].factor.type, FactorType::kGravity);
  // A 2D update keeps the first kind's bytes.
  const std::optional<std::string> plain =
      EncodeCompactUpdate(ParseSessionUpdateParams(EveryKindOfUpdate()));
  ASSERT_TRUE(plain.has_value());
  EXPECT_EQ(plain->front(), kCompactUpdateTag);
}

TEST(CompactUpdateTest, RandomPose3MeasurementsComeBackBitForBit) {
  std::mt19937_64 rng(11);
  std::normal_distribution<double> n(0.0, 1.0);
  int compact = 0;
  for (int trial = 0; trial < 300; ++trial) {
    Eigen::Vector4d q(n(rng), n(rng), n(rng), n(rng));
    q.normalize();
    const json params = {
        {"session", "s-1"},
        {"poses", {{{"key", 1}}}},
        {"factors",
         {{{"type", "odom3"},
           {"keys", {0, 1}},
           {"z", {n(rng), n(rng), n(rng), q[0], q[1], q[2], q[3]}}}}}};
    const SessionUpdateParams parsed =
        ParseSessionUpdateParams(params, Space::kSe3);
    const std::optional<std::string> bytes = EncodeCompactUpdate(parsed);
    if (!bytes) continue;
    ++compact;
    EXPECT_TRUE(SameUpdate(DecodeCompactUpdate(*bytes), parsed));
  }
  EXPECT_EQ(compact, 300);  // the yaw's angle is always found
}

TEST(CompactUpdateTest, RandomPosesComeBackBitForBit) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> angle(-3.14159, 3.14159);
  std::uniform_real_distribution<double> coordinate(-1e4, 1e4);
  for (int i = 0; i < 2000; ++i) {
    const json params = {
        {"session", "s-1"},
        {"poses",
         {{{"key", 1},
           {"gt", {coordinate(rng), coordinate(rng), angle(rng)}}}}},
        {"factors",
         {{{"type", "odom"},
           {"keys", {0, 1}},
           {"z", {coordinate(rng), coordinate(rng), angle(rng) * 1e-3}}}}}};
    const SessionUpdateParams parsed = ParseSessionUpdateParams(params);
    const std::optional<std::string> bytes = EncodeCompactUpdate(parsed);
    ASSERT_TRUE(bytes.has_value()) << params.dump();
    ASSERT_TRUE(SameUpdate(DecodeCompactUpdate(*bytes), parsed));
  }
}

// An angle past ±π is read as SO2(θ), which no angle in [-π, π] gives back
// exactly every time: such an update is either exact or stored as text.
TEST(CompactUpdateTest, AnUpdateThatWouldNotComeBackExactlyStaysJson) {
  const json params = {
      {"session", "s-1"},
      {"poses",
       {{{"key", 1},
         {"gt", {-5112.46008530523, -9427.069184082311, -3.183421044464137}}}}},
      {"factors", json::array()}};
  const SessionUpdateParams parsed = ParseSessionUpdateParams(params);
  EXPECT_FALSE(EncodeCompactUpdate(parsed).has_value());
  const std::string record = UpdateRecord(parsed, params);
  EXPECT_FALSE(IsCompactUpdate(record));
  EXPECT_EQ(DecodeStoredRecord(record).at("params"), params);
  std::mt19937_64 rng(4);
  std::uniform_real_distribution<double> angle(-7.0, 7.0);
  for (int i = 0; i < 1000; ++i) {
    const SessionUpdateParams wide = ParseSessionUpdateParams(
        {{"session", "s-1"},
         {"poses", {{{"key", 1}, {"gt", {0.5, 0.25, angle(rng)}}}}}});
    if (const std::optional<std::string> bytes = EncodeCompactUpdate(wide)) {
      ASSERT_TRUE(SameUpdate(DecodeCompactUpdate(*bytes), wide));
    }
  }
}

TEST(CompactUpdateTest, SameUpdateSeesAOneUlpDifference) {
  const SessionUpdateParams a = ParseSessionUpdateParams(EveryKindOfUpdate());
  SessionUpdateParams b = a;
  b.factors[3].factor.z_xy.y() =
      std::nextafter(b.factors[3].factor.z_xy.y(), 9.0);
  EXPECT_FALSE(SameUpdate(a, b));
  b = a;
  b.poses[1].gt.reset();
  EXPECT_FALSE(SameUpdate(a, b));
  b = a;
  b.poses[1].t = std::nextafter(*a.poses[1].t, 0.0);
  EXPECT_FALSE(SameUpdate(a, b));
  b.poses[1].t.reset();
  EXPECT_FALSE(SameUpdate(a, b));
}

TEST(CompactUpdateTest, DamagedBytesAreRefused) {
  const std::string bytes =
      *EncodeCompactUpdate(ParseSessionUpdateParams(EveryKindOfUpdate()));
  for (std::size_t n = 0; n < bytes.size(); ++n) {
    EXPECT_THROW(DecodeCompactUpdate(bytes.substr(0, n)), ParseError) << n;
  }
  EXPECT_THROW(DecodeCompactUpdate(bytes + "x"), ParseError);
  std::string bad_type = bytes;
  // The first factor's type: after the tag, the session and the poses.
  const SessionUpdateParams parsed = DecodeCompactUpdate(bytes);
  std::size_t at = 1 + 4 + parsed.session.size() + 4;
  for (const PoseIn& pose : parsed.poses) {
    at += 9 + (pose.guess ? 24 : 0) + (pose.gt ? 24 : 0) + (pose.t ? 8 : 0);
  }
  bad_type[at + 4] = 100;
  EXPECT_THROW(DecodeCompactUpdate(bad_type), ParseError);
  // A pose flag this version does not know (the first pose's flags byte).
  std::string bad_flags = bytes;
  bad_flags[1 + 4 + parsed.session.size() + 4 + 8] |= 8;
  EXPECT_THROW(DecodeCompactUpdate(bad_flags), ParseError);
  EXPECT_THROW(DecodeCompactUpdate(R"({"op":"update"})"), ParseError);
}

TEST(CompactUpdateTest, UpdateRecordIsCompactAndOtherRecordsStayJson) {
  const json params = EveryKindOfUpdate();
  const std::string record =
      UpdateRecord(ParseSessionUpdateParams(params), params);
  EXPECT_TRUE(IsCompactUpdate(record));
  EXPECT_EQ(DecodeStoredRecord(record), (json{{"op", "update"}}));
  const std::string text = JsonRecord("update", params);
  EXPECT_FALSE(IsCompactUpdate(text));
  EXPECT_EQ(DecodeStoredRecord(text).at("params"), params);
  EXPECT_THROW(DecodeStoredRecord("{not json"), ParseError);
}

}  // namespace
}  // namespace sigmad::server
