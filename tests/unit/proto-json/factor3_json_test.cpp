// The JSON forms of SE(3) poses and 3D factors (factor_json.h), and which
// types a reader takes by its space.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

#include "sigmad/graph/factor.h"
#include "sigmad/proto/factor_json.h"

namespace sigmad {
namespace {

using nlohmann::json;

const ObservationModel kNoModel;

SE3 SomePose() {
  return SE3(Vector3(1.5, -2.0, 0.75), SO3::FromRollPitchYaw(0.1, -0.2, 2.9));
}

DiagonalNoise Sigmas(int n, double first) {
  Eigen::VectorXd s(n);
  for (int i = 0; i < n; ++i) s[i] = first + 0.01 * i;
  return DiagonalNoise(s);
}

// Reads `j` as an se3 session's factor.
Factor Read3(const json& j) {
  return FactorFromJson(j, "f", nullptr, nullptr, Space::kSe3).factor;
}

// The path and reason of the JsonFieldError reading `j` in `space` throws.
std::pair<std::string, std::string> Failure(const json& j, Space space) {
  try {
    FactorFromJson(j, "f", nullptr, nullptr, space);
  } catch (const JsonFieldError& e) {
    return {e.path(), e.reason()};
  }
  ADD_FAILURE() << j.dump() << " was read";
  return {};
}

void ExpectSameFactor(const Factor& a, const Factor& b) {
  EXPECT_EQ(a.type, b.type);
  EXPECT_EQ(a.keys, b.keys);
  EXPECT_EQ(a.beacon, b.beacon);
  EXPECT_NEAR(a.z.x(), b.z.x(), 1e-12);
  EXPECT_NEAR(a.z.y(), b.z.y(), 1e-12);
  EXPECT_NEAR(a.z.theta(), b.z.theta(), 1e-12);
  EXPECT_NEAR(a.z_xy.x(), b.z_xy.x(), 1e-12);
  EXPECT_NEAR(a.z_xy.y(), b.z_xy.y(), 1e-12);
  EXPECT_NEAR(a.z_scalar, b.z_scalar, 1e-12);
  EXPECT_EQ(a.noise.dim(), b.noise.dim());
  EXPECT_EQ(a.noise.sigmas(), b.noise.sigmas());
}

TEST(Factor3JsonTest, EveryTypeRoundTrips) {
  const Factor factors[] = {
      Factor::Odom3(3, 4, SomePose(), Sigmas(6, 0.1)),
      Factor::Between3(1, 9, SomePose().Inverse(), Sigmas(6, 0.2)),
      Factor::Gps3(2, SomePose(), Sigmas(6, 0.5)),
      Factor::Prior3(0, SE3(), Sigmas(6, 0.001)),
      Factor::GpsXyz(5, Vector3(4.0, -1.0, 12.5), Sigmas(3, 1.5)),
      Factor::Altitude(6, 101.25, Sigmas(1, 0.3)),
      Factor::Gravity(7, Vector3(0.1, -0.05, 2.0), Sigmas(2, 0.02)),
      Factor::Range3(8, 4, Vector3::Zero(), 17.5, Sigmas(1, 0.4))};
  for (const Factor& f : factors) {
    SCOPED_TRACE(std::string(FactorTypeName(f.type)));
    const json j = FactorToJson(f, kNoModel);
    const Factor back = Read3(j);
    ExpectSameFactor(f, back);
    // Written again, the same JSON (the pose's numbers to rounding: a
    // factor keeps its rotation as Euler angles, factor.h).
    json again = FactorToJson(back, kNoModel);
    json first = j;
    if (j["z"].is_array()) {
      ASSERT_EQ(again["z"].size(), j["z"].size());
      for (std::size_t k = 0; k < j["z"].size(); ++k) {
        EXPECT_NEAR(again["z"][k].get<double>(), j["z"][k].get<double>(),
                    1e-15);
      }
      again.erase("z");
      first.erase("z");
    }
    EXPECT_EQ(again, first);
  }
}

TEST(Factor3JsonTest, TheFormsAreAsDocumented) {
  const json odom3 = FactorToJson(
      Factor::Odom3(0, 1, SE3(Vector3(1, 2, 3), SO3()), Sigmas(6, 0.1)),
      kNoModel);
  EXPECT_EQ(odom3["type"], "odom3");
  EXPECT_EQ(odom3["keys"], json({0, 1}));
  EXPECT_EQ(odom3["z"], json({1.0, 2.0, 3.0, 1.0, 0.0, 0.0, 0.0}));
  EXPECT_EQ(odom3["sigmas"].size(), 6u);
  const json gravity = FactorToJson(
      Factor::Gravity(2, Vector3(0, 0, 9.81), Sigmas(2, 0.1)), kNoModel);
  EXPECT_EQ(gravity["z"], json({0.0, 0.0, 1.0}));  // kept normalized
  EXPECT_EQ(
      FactorToJson(Factor::Altitude(2, 7.5, Sigmas(1, 0.1)), kNoModel).at("z"),
      7.5);
  // A pose reads as Hamilton (qw first): a quarter turn about z.
  const double h = std::sqrt(0.5);
  const Factor gps3 = Read3({{"type", "gps3"},
                             {"keys", {0}},
                             {"z", {1, 2, 3, h, 0, 0, h}},
                             {"sigmas", {1, 1, 1, 0.1, 0.1, 0.1}}});
  const Vector3 x = gps3.pose3_z().rotation().Rotate(Vector3::UnitX());
  EXPECT_NEAR(x.y(), 1.0, 1e-12);
  EXPECT_NEAR(gps3.pose3_z().z(), 3.0, 1e-15);
}

TEST(Factor3JsonTest, AQuaternionIsUnitWithin1e6ThenNormalized) {
  const auto prior = [](double scale) {
    return json{{"type", "prior3"},
                {"keys", {0}},
                {"z", {0, 0, 0, 0.6 * scale, 0.8 * scale, 0, 0}}};
  };
  EXPECT_EQ(Failure(prior(1.2), Space::kSe3),
            std::make_pair(std::string("f.z"),
                           std::string("a quaternion must have unit length "
                                       "within 1e-6 (|q| = 1.2)")));
  EXPECT_EQ(Failure(prior(1.0 + 2e-6), Space::kSe3).first, "f.z");
  EXPECT_EQ(Failure(prior(0.0), Space::kSe3).second,
            "a quaternion must have unit length within 1e-6 (|q| = 0)");
  const Factor near = Read3(prior(1.0 + 5e-7));
  const Eigen::Quaterniond q = near.pose3_z().rotation().Quaternion();
  EXPECT_NEAR(q.norm(), 1.0, 1e-15);
  EXPECT_NEAR(q.w(), 0.6, 1e-12);
}

TEST(Factor3JsonTest, BadMeasurementsNameTheirField) {
  struct Case {
    json factor;
    std::string path;
    std::string reason;
  };
  const Case cases[] = {
      {{{"type", "odom3"}, {"keys", {0, 1}}, {"z", {1, 2, 3}}},
       "f.z",
       "expected an array of 7 numbers, got 3 elements"},
      {{{"type", "odom3"},
        {"keys", {0, 1}},
        {"z", {0, 0, 0, 1, 0, 0, 0}},
        {"sigmas", {1, 1, 1}}},
       "f.sigmas",
       "expected an array of 6 numbers, got 3 elements"},
      {{{"type", "gps_xyz"}, {"keys", {0}}, {"z", {1, 2}}},
       "f.z",
       "expected an array of 3 numbers, got 2 elements"},
      {{{"type", "gravity"}, {"keys", {0}}, {"z", {0, 0, 0}}},
       "f.z",
       "the measured up direction must be non-zero"},
      {{{"type", "gravity"},
        {"keys", {0}},
        {"z", {0, 0, 1}},
        {"sigmas", {1, 1, 1}}},
       "f.sigmas",
       "expected an array of 2 numbers, got 3 elements"},
      {{{"type", "altitude"},
        {"keys", {0}},
        {"z", std::numeric_limits<double>::quiet_NaN()}},
       "f.z",
       "expected a finite number, got NaN"},
      {{{"type", "gps3"},
        {"keys", {0}},
        {"z", {0, 0, std::numeric_limits<double>::infinity(), 1, 0, 0, 0}}},
       "f.z[2]",
       "expected a finite number, got an infinity"},
      {{{"type", "range"}, {"keys", {0}}, {"z", 3.0}},
       "f",
       "missing field \"beacon\""},
      {{{"type", "odom3"}, {"keys", {0}}, {"z", {0, 0, 0, 1, 0, 0, 0}}},
       "f.keys",
       "a factor of type odom3 has 2 keys, got 1"},
  };
  for (const Case& c : cases) {
    EXPECT_EQ(Failure(c.factor, Space::kSe3), std::make_pair(c.path, c.reason))
        << c.factor.dump();
  }
}

TEST(Factor3JsonTest, EachSpaceTakesItsOwnTypes) {
  const json odom = {{"type", "odom"}, {"keys", {0, 1}}, {"z", {1, 0, 0}}};
  EXPECT_EQ(Failure(odom, Space::kSe3),
            std::make_pair(std::string("f.type"),
                           std::string("odom measures SE(2) poses; this is an "
                                       "se3 session: use odom3")));
  const json heading = {{"type", "heading"}, {"keys", {0}}, {"z", 0.1}};
  EXPECT_EQ(Failure(heading, Space::kSe3).second,
            "heading measures SE(2) poses; this is an se3 session (known "
            "types: range odom3 between3 gps3 prior3 gps_xyz altitude "
            "gravity)");
  EXPECT_EQ(
      Failure({{"type", "lidar"}, {"keys", {0}}, {"z", 1}}, Space::kSe3).second,
      "unknown factor type \"lidar\"; known types: range odom3 "
      "between3 gps3 prior3 gps_xyz altitude gravity");
  // An se2 reader names the space that takes the type.
  const json odom3 = {
      {"type", "odom3"}, {"keys", {0, 1}}, {"z", {0, 0, 0, 1, 0, 0, 0}}};
  EXPECT_EQ(Failure(odom3, Space::kSe2),
            std::make_pair(std::string("f.type"),
                           std::string("odom3 measures SE(3) poses; this is "
                                       "an se2 session: create the session "
                                       "with \"space\": \"se3\"")));
  EXPECT_EQ(
      Failure({{"type", "lidar"}, {"keys", {0}}, {"z", 1}}, Space::kSe2).second,
      "unknown factor type \"lidar\"; known types: odom between gps "
      "gps_xy prior range heading bearing_range");
  // range is in both: a pose3's to a beacon in 3D.
  const Factor range =
      Read3({{"type", "range"}, {"keys", {2}}, {"beacon", 7}, {"z", 4.5}});
  EXPECT_EQ(range.beacon, 7);
  EXPECT_EQ(range.z_scalar, 4.5);
}

TEST(Factor3JsonTest, Pose3Forms) {
  const SE3 pose = SomePose();
  const json j = PoseToJson(pose);
  ASSERT_EQ(j.size(), 7u);
  EXPECT_GE(j[3].get<double>(), 0.0);  // the canonical quaternion
  const SE3 back = Pose3FromJson(j, "p");
  EXPECT_LT((back.Between(pose).Log()).norm(), 1e-15);
  try {
    Pose3FromJson({1, 2, 3}, "params.poses[0].guess");
    ADD_FAILURE() << "read";
  } catch (const JsonFieldError& e) {
    EXPECT_EQ(std::string(e.what()),
              "params.poses[0].guess: expected an array of 7 numbers, got 3 "
              "elements");
  }
}

}  // namespace
}  // namespace sigmad
