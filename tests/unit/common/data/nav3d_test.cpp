#include "sigmad/data/nav3d.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "sigmad/error.h"
#include "sigmad/graph/factor_linearization.h"

namespace sigmad {
namespace {

Nav3dOptions Options(const std::string& preset, int trajectories, int steps,
                     std::uint64_t seed) {
  Nav3dOptions options = Nav3dOptions::Preset(preset);
  options.trajectories = trajectories;
  options.steps = steps;
  options.seed = seed;
  return options;
}

TEST(Nav3d, StepsHoldOdometryAndAGpsFixEveryFifthPose) {
  const Dataset d = GenerateNav3d(Options("d1", 2, 23, 4));
  ASSERT_EQ(d.trajectories.size(), 2u);
  EXPECT_EQ(d.preset, "nav3d-d1");
  for (const Trajectory& t : d.trajectories) {
    EXPECT_TRUE(t.is_se3());
    EXPECT_TRUE(t.has_ground_truth());
    EXPECT_TRUE(t.ground_truth.empty());
    ASSERT_EQ(t.num_steps(), 23u);
    for (std::size_t k = 0; k < t.num_steps(); ++k) {
      const auto step = t.StepFactors(k);
      const std::size_t expected = (k > 0 ? 1 : 0) + (k % 5 == 0 ? 1 : 0);
      ASSERT_EQ(step.size(), expected) << k;
      if (k > 0) {
        EXPECT_EQ(step[0].type, FactorType::kOdom3);
        EXPECT_EQ(step[0].keys[0], k - 1);
        EXPECT_EQ(step[0].keys[1], k);
      }
      if (k % 5 == 0) {
        EXPECT_EQ(step.back().type, FactorType::kGps3);
      }
    }
  }
  EXPECT_EQ(d.trajectories[0].name, "traj-000");
  EXPECT_EQ(d.trajectories[1].name, "traj-001");
}

TEST(Nav3d, IsDeterministicAndLongerRunsExtendShorterOnes) {
  const Dataset a = GenerateNav3d(Options("d1", 1, 40, 7));
  const Dataset b = GenerateNav3d(Options("d1", 1, 60, 7));
  const Dataset c = GenerateNav3d(Options("d1", 1, 40, 8));
  for (std::size_t t = 0; t < 40; ++t) {
    ASSERT_EQ(a.trajectories[0].ground_truth3[t].Vector(),
              b.trajectories[0].ground_truth3[t].Vector())
        << t;
  }
  for (std::size_t i = 0; i < a.trajectories[0].num_factors(); ++i) {
    ASSERT_EQ(a.trajectories[0].factors()[i].pose3_z().Vector(),
              b.trajectories[0].factors()[i].pose3_z().Vector())
        << i;
  }
  EXPECT_NE(a.trajectories[0].ground_truth3[5].Vector(),
            c.trajectories[0].ground_truth3[5].Vector());
}

TEST(Nav3d, PathsStayInTheBoxBankedAndClimbingWithinTheirBounds) {
  const Dataset d = GenerateNav3d(Options("d1", 4, 2000, 11));
  double max_roll = 0.0, max_pitch = 0.0, min_z = 1e9, max_z = -1e9;
  for (const Trajectory& t : d.trajectories) {
    for (std::size_t k = 0; k < t.ground_truth3.size(); ++k) {
      const SE3& x = t.ground_truth3[k];
      ASSERT_GT(x.x(), kNav3dXMin);
      ASSERT_LT(x.x(), kNav3dXMax);
      ASSERT_GT(x.y(), kNav3dYMin);
      ASSERT_LT(x.y(), kNav3dYMax);
      ASSERT_GT(x.z(), kNav3dZMin);
      ASSERT_LT(x.z(), kNav3dZMax);
      const Vector3 rpy = x.rotation().RollPitchYaw();
      max_roll = std::max(max_roll, std::abs(rpy[0]));
      max_pitch = std::max(max_pitch, std::abs(rpy[1]));
      min_z = std::min(min_z, x.z());
      max_z = std::max(max_z, x.z());
      if (k == 0) continue;
      // 1 m a step, ahead along the body x axis.
      const SE3 motion = t.ground_truth3[k - 1].Between(x);
      ASSERT_NEAR(motion.translation().norm(), 1.0, 1e-9) << k;
      ASSERT_GT(motion.translation().x(), 0.8) << k;
    }
  }
  EXPECT_LE(max_roll, kNav3dBank * 0.35 + 1e-12);
  EXPECT_LE(max_pitch, kNav3dMaxClimb + 1e-12);
  // It banks, climbs and uses the height it has.
  EXPECT_GT(max_roll, 0.2);
  EXPECT_GT(max_pitch, 0.15);
  EXPECT_GT(max_z - min_z, 15.0);
}

// The errors of the factors at the ground truth are the normal draws: zero
// mean, the generating sigmas, per component.
TEST(Nav3d, ErrorsAtTheGroundTruthHaveTheGeneratingSigmas) {
  const Dataset d = GenerateNav3d(Options("d1", 10, 400, 3));
  Vector6 sum[2] = {Vector6::Zero(), Vector6::Zero()};
  Vector6 squares[2] = {Vector6::Zero(), Vector6::Zero()};
  double count[2] = {0, 0};
  for (const Trajectory& t : d.trajectories) {
    const Values truth = t.GroundTruthValues();
    for (const Factor& f : t.factors()) {
      const int i = f.type == FactorType::kOdom3 ? 0 : 1;
      const Vector6 e = FactorErrorAt(f, truth);
      sum[i] += e;
      squares[i] += e.cwiseProduct(e);
      count[i] += 1.0;
    }
  }
  const Nav3dOptions o = Nav3dOptions::Preset("d1");
  const Vector6 sigmas[2] = {o.odom_sigmas, o.gps_sigmas};
  for (int i = 0; i < 2; ++i) {
    for (int c = 0; c < 6; ++c) {
      const double rms = std::sqrt(squares[i][c] / count[i]);
      EXPECT_NEAR(rms / sigmas[i][c], 1.0, 0.08) << i << " " << c;
      EXPECT_LT(std::abs(sum[i][c] / count[i]), 0.15 * sigmas[i][c])
          << i << " " << c;
    }
  }
}

TEST(Nav3d, TheMisspecifiedPresetBiasesTheOdometry) {
  const Dataset d = GenerateNav3d(Options("mis", 3, 300, 5));
  double x = 0.0, yaw = 0.0, n = 0.0;
  for (const Trajectory& t : d.trajectories) {
    const Values truth = t.GroundTruthValues();
    for (const Factor& f : t.factors()) {
      if (f.type != FactorType::kOdom3) continue;
      const Vector6 e = FactorErrorAt(f, truth);  // Log(z⁻¹ xᵢ⁻¹ xⱼ)
      x += e[0];
      yaw += e[5];
      n += 1.0;
    }
  }
  // The measured step is 1.1 m, turned 0.02 rad more than the true one.
  EXPECT_NEAR(x / n, -0.1, 0.01);
  EXPECT_NEAR(yaw / n, -0.02, 0.003);
}

TEST(Nav3d, RefusesBadOptionsByName) {
  EXPECT_THROW(Nav3dOptions::Preset("d3"), InvalidArgumentError);
  Nav3dOptions o = Nav3dOptions::Preset("d1");
  o.gps_every = 0;
  EXPECT_NE(o.Validate().find("gps_every"), std::string::npos);
  o = Nav3dOptions::Preset("d1");
  o.odom_sigmas[4] = -1.0;
  EXPECT_NE(o.Validate().find("odom_sigmas[4]"), std::string::npos);
  o = Nav3dOptions::Preset("d1");
  o.misspecification.gps_outlier_dof = 1.5;
  EXPECT_NE(o.Validate().find("gps_outlier_dof"), std::string::npos);
  EXPECT_THROW(GenerateNav3d(o), InvalidArgumentError);
}

}  // namespace
}  // namespace sigmad
