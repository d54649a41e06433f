// Features and feature models (DESIGN.md §4a): what each feature reads from
// a factor, the carried features' limits, and ObservationModel::Apply's
// evaluation of log q = log q₀ + Σ wⱼ fⱼ (σ, s, c) and β = β₀ + Σ wⱼ fⱼ.
#include "sigmad/graph/feature.h"

#include <gtest/gtest.h>

#include <cmath>

#include "sigmad/error.h"
#include "sigmad/graph/observation_model.h"

namespace sigmad {
namespace {

const DiagonalNoise kUnit3 = DiagonalNoise::Isotropic(3, 1.0);
const DiagonalNoise kUnit1 = DiagonalNoise::Isotropic(1, 1.0);

TEST(FactorFeatures, SetGetReplaceAndLimits) {
  FactorFeatures f;
  f.Set("hdop", 1.3);
  f.Set("dt", 0.2);
  f.Set("hdop", 1.5);  // replaces
  EXPECT_EQ(f.size(), 2);
  EXPECT_EQ(f.Get("hdop"), 1.5);
  EXPECT_EQ(f.Get("dt"), 0.2);
  EXPECT_FALSE(f.Get("sats").has_value());
  EXPECT_THROW(f.Set("Hdop", 1.0), InvalidArgumentError);
  EXPECT_THROW(f.Set("9x", 1.0), InvalidArgumentError);
  EXPECT_THROW(f.Set("a-b", 1.0), InvalidArgumentError);
  EXPECT_THROW(f.Set("", 1.0), InvalidArgumentError);
  EXPECT_THROW(f.Set("abcdefghijklmnop", 1.0), InvalidArgumentError);
  EXPECT_NO_THROW(f.Set("abcdefghijklmno", 1.0));  // 15 characters
  EXPECT_THROW(f.Set("x", std::nan("")), InvalidArgumentError);
  // A built-in's name would be a feature no model can read.
  EXPECT_THROW(f.Set("dist", 1.0), InvalidArgumentError);
  EXPECT_THROW(f.Set("log_dt", 1.0), InvalidArgumentError);
  f.Set("sats", 9.0);
  EXPECT_THROW(f.Set("fifth", 1.0), InvalidArgumentError);
  EXPECT_EQ(f.size(), 4);
  // Equality ignores the order features were set in.
  FactorFeatures g;
  g.Set("sats", 9.0);
  g.Set("abcdefghijklmno", 1.0);
  g.Set("dt", 0.2);
  g.Set("hdop", 1.5);
  EXPECT_EQ(f, g);
  g.Set("dt", 0.3);
  EXPECT_FALSE(f == g);
}

TEST(Feature, EachBuiltInReadsItsPartOfTheMeasurement) {
  Factor odom = Factor::Odom(0, 1, SE2(0.6, -0.8, -0.3), kUnit3);
  odom.features.Set("dt", 0.25);
  Factor range = Factor::Range(4, 3, Vector2(1, 2), 12.5, kUnit1);
  EXPECT_DOUBLE_EQ(Feature::Parse("dist").Evaluate(odom), 1.0);
  EXPECT_DOUBLE_EQ(Feature::Parse("turn").Evaluate(odom), 0.3);
  EXPECT_DOUBLE_EQ(Feature::Parse("log_dt").Evaluate(odom), std::log(0.25));
  EXPECT_DOUBLE_EQ(Feature::Parse("dt").Evaluate(odom), 0.25);
  EXPECT_EQ(Feature::Parse("range").Evaluate(range), 12.5);
  EXPECT_EQ(Feature::Parse("beacon:3").Evaluate(range), 1.0);
  EXPECT_EQ(Feature::Parse("beacon:2").Evaluate(range), 0.0);
  EXPECT_EQ(Feature::Parse("beacon:03").name(), "beacon:3");
  EXPECT_EQ(Feature::Parse("dist").kind(), FeatureKind::kDistance);
  EXPECT_EQ(Feature::Parse("hdop").kind(), FeatureKind::kCarried);
}

TEST(Feature, BadNamesWrongTypesAndMissingValuesAreErrors) {
  EXPECT_THROW(Feature::Parse("beacon:"), InvalidArgumentError);
  EXPECT_THROW(Feature::Parse("beacon:-1"), InvalidArgumentError);
  EXPECT_THROW(Feature::Parse("beacon:x"), InvalidArgumentError);
  EXPECT_THROW(Feature::Parse("HDOP"), InvalidArgumentError);
  EXPECT_NE(Feature::Parse("dist").CheckType(FactorType::kGps), "");
  EXPECT_NE(Feature::Parse("range").CheckType(FactorType::kOdom), "");
  EXPECT_EQ(Feature::Parse("turn").CheckType(FactorType::kBetween), "");
  EXPECT_EQ(Feature::Parse("hdop").CheckType(FactorType::kGpsXy), "");
  const Factor gps =
      Factor::GpsXy(7, Vector2(1, 2), DiagonalNoise(Eigen::Vector2d(1, 1)));
  try {
    Feature::Parse("hdop").Evaluate(gps);
    FAIL() << "no hdop carried";
  } catch (const InvalidArgumentError& e) {
    EXPECT_NE(std::string(e.what()).find("pose 7"), std::string::npos)
        << e.what();
  }
  Factor odom = Factor::Odom(0, 1, SE2(1, 0, 0), kUnit3);
  odom.features.Set("dt", 0.0);
  EXPECT_THROW(Feature::Parse("log_dt").Evaluate(odom), InvalidArgumentError);
}

TEST(FeatureModel, ApplyEvaluatesTheFormulasPerFactor) {
  ObservationModel m;
  m.Set(FactorType::kOdom, DiagonalNoise(Eigen::Vector3d(0.1, 0.2, 0.05)));
  m.SetScale(FactorType::kOdom, 1.02);
  m.Set(FactorType::kRange, DiagonalNoise::Isotropic(1, 0.3));
  m.SetBias(FactorType::kRange, 0.1);
  m.SetRobust(FactorType::kRange, RobustKernel::Make(RobustKind::kHuber, 2.0));
  const Feature dist = Feature::Parse("dist");
  const Feature turn = Feature::Parse("turn");
  m.SetFeatureWeight(FactorType::kOdom, Quantity::kSigma, 0, dist, 0.5);
  m.SetFeatureWeight(FactorType::kOdom, Quantity::kSigma, 0, turn, 2.0);
  m.SetFeatureWeight(FactorType::kOdom, Quantity::kSigma, 2, turn, -1.0);
  m.SetFeatureWeight(FactorType::kOdom, Quantity::kScale, 0, turn, 0.1);
  m.SetFeatureWeight(FactorType::kRange, Quantity::kSigma, 0,
                     Feature::Parse("range"), 0.05);
  m.SetFeatureWeight(FactorType::kRange, Quantity::kBias, 0,
                     Feature::Parse("beacon:1"), -0.4);
  m.SetFeatureWeight(FactorType::kRange, Quantity::kRobust, 0,
                     Feature::Parse("quality"), 0.3);
  EXPECT_TRUE(m.HasFeatures(FactorType::kOdom));
  EXPECT_FALSE(m.HasFeatures(FactorType::kGps));

  Factor odom = Factor::Odom(0, 1, SE2(0.8, 0.6, 0.2), kUnit3);
  m.Apply(odom);
  EXPECT_DOUBLE_EQ(odom.noise.sigmas()[0],
                   0.1 * std::exp(0.5 * 1.0 + 2.0 * 0.2));
  EXPECT_DOUBLE_EQ(odom.noise.sigmas()[1], 0.2);
  EXPECT_DOUBLE_EQ(odom.noise.sigmas()[2], 0.05 * std::exp(-0.2));
  EXPECT_DOUBLE_EQ(odom.scale, 1.02 * std::exp(0.1 * 0.2));

  Factor range = Factor::Range(3, 1, Vector2(0, 0), 10.0, kUnit1);
  range.features.Set("quality", 2.0);
  m.Apply(range);
  EXPECT_DOUBLE_EQ(range.noise.sigmas()[0], 0.3 * std::exp(0.05 * 10.0));
  EXPECT_DOUBLE_EQ(range.bias, 0.1 - 0.4);
  EXPECT_DOUBLE_EQ(range.robust().c, 2.0 * std::exp(0.3 * 2.0));
  Factor other = Factor::Range(3, 2, Vector2(0, 0), 10.0, kUnit1);
  other.features.Set("quality", 0.0);
  m.Apply(other);
  EXPECT_DOUBLE_EQ(other.bias, 0.1);
  // A factor without the carried feature the model reads is an error.
  Factor bare = Factor::Range(3, 2, Vector2(0, 0), 10.0, kUnit1);
  EXPECT_THROW(m.Apply(bare), InvalidArgumentError);
}

TEST(FeatureModel, ZeroWeightsAreThePlainModelAndWeightsCompare) {
  ObservationModel plain;
  plain.Set(FactorType::kGps, DiagonalNoise(Eigen::Vector3d(1.0, 0.5, 0.1)));
  ObservationModel zero = plain;
  zero.SetFeatureWeight(FactorType::kGps, Quantity::kSigma, 1,
                        Feature::Parse("hdop"), 0.0);
  Factor a = Factor::Gps(2, SE2(1, 2, 3), kUnit3);
  Factor b = a;
  plain.Apply(a);
  zero.Apply(b);  // a zero weight reads nothing: no hdop needed
  EXPECT_EQ(a.noise.sigmas(), b.noise.sigmas());
  EXPECT_FALSE(plain == zero) << "the term is part of the model";
  EXPECT_EQ(zero.FeatureWeightOf(FactorType::kGps, Quantity::kSigma, 1,
                                 Feature::Parse("hdop")),
            0.0);
  ObservationModel other = zero;
  other.SetFeatureWeight(FactorType::kGps, Quantity::kSigma, 1,
                         Feature::Parse("hdop"), 0.2);
  EXPECT_FALSE(other == zero);
  EXPECT_EQ(other.Features(FactorType::kGps, Quantity::kSigma, 1).size(), 1u);
}

TEST(FeatureModel, SetFeatureWeightRejectsWhatCannotApply) {
  ObservationModel m;
  m.Set(FactorType::kGps, kUnit3);
  const Feature dist = Feature::Parse("dist");
  EXPECT_THROW(
      m.SetFeatureWeight(FactorType::kGps, Quantity::kSigma, 0, dist, 1.0),
      InvalidArgumentError);
  EXPECT_THROW(m.SetFeatureWeight(FactorType::kGps, Quantity::kBias, 0,
                                  Feature::Parse("hdop"), 1.0),
               InvalidArgumentError);
  EXPECT_THROW(m.SetFeatureWeight(FactorType::kGps, Quantity::kSigma, 3,
                                  Feature::Parse("hdop"), 1.0),
               InvalidArgumentError);
  EXPECT_THROW(m.SetFeatureWeight(FactorType::kGps, Quantity::kSigma, 0,
                                  Feature::Parse("hdop"), INFINITY),
               InvalidArgumentError);
  EXPECT_THROW(m.SetFeatureWeight(FactorType::kGps, Quantity::kRobust, 0,
                                  Feature::Parse("hdop"), 1.0),
               InvalidArgumentError)
      << "no kernel to scale";
}

TEST(FeatureModel, TermsAreKeptInNameOrder) {
  ObservationModel a, b;
  for (ObservationModel* m : {&a, &b}) {
    m->Set(FactorType::kGps, kUnit3);
  }
  for (const char* f : {"sats", "hdop", "age"}) {
    a.SetFeatureWeight(FactorType::kGps, Quantity::kSigma, 0, Feature::Parse(f),
                       0.1);
  }
  for (const char* f : {"age", "sats", "hdop"}) {
    b.SetFeatureWeight(FactorType::kGps, Quantity::kSigma, 0, Feature::Parse(f),
                       0.1);
  }
  EXPECT_EQ(a, b);
  const auto terms = a.Features(FactorType::kGps, Quantity::kSigma, 0);
  ASSERT_EQ(terms.size(), 3u);
  EXPECT_EQ(terms[0].feature.name(), "age");
  EXPECT_EQ(terms[2].feature.name(), "sats");
}

// bearing_range: range reads its measured range, beacon:ID its beacon (0
// between poses), robot:N the robot it carries.
TEST(Feature, BearingRangeReadsItsRangeBeaconAndRobot) {
  const DiagonalNoise unit2 = DiagonalNoise::Isotropic(2, 1.0);
  Factor seen =
      Factor::BearingRangeToBeacon(3, 5, Vector2(1, 2), 0.4, 7.5, unit2);
  seen.features.Set("robot", 2);
  Factor robot = Factor::BearingRange(3, 8, -0.2, 4.0, unit2);
  robot.features.Set("robot", 1);
  EXPECT_EQ(Feature::Parse("range").Evaluate(seen), 7.5);
  EXPECT_EQ(Feature::Parse("range").Evaluate(robot), 4.0);
  EXPECT_EQ(Feature::Parse("beacon:5").Evaluate(seen), 1.0);
  EXPECT_EQ(Feature::Parse("beacon:5").Evaluate(robot), 0.0);
  EXPECT_EQ(Feature::Parse("robot:2").Evaluate(seen), 1.0);
  EXPECT_EQ(Feature::Parse("robot:2").Evaluate(robot), 0.0);
  EXPECT_EQ(Feature::Parse("robot:1").Evaluate(robot), 1.0);
  EXPECT_EQ(Feature::Parse("robot:02").name(), "robot:2");
  EXPECT_EQ(Feature::Parse("robot:0").kind(), FeatureKind::kRobot);
  for (FactorType type : {FactorType::kRange, FactorType::kBearingRange}) {
    EXPECT_EQ(Feature::Parse("range").CheckType(type), "");
    EXPECT_EQ(Feature::Parse("beacon:1").CheckType(type), "");
  }
  EXPECT_EQ(Feature::Parse("beacon:1").CheckType(FactorType::kOdom),
            "feature beacon:1 is of range and bearing_range factors, not of "
            "odom");
  // Any factor may carry the robot that measured it.
  for (FactorType type : kAllFactorTypes) {
    EXPECT_EQ(Feature::Parse("robot:3").CheckType(type), "");
  }
  Factor odom = Factor::Odom(0, 1, SE2(1, 0, 0), kUnit3);
  odom.features.Set("robot", 3);
  EXPECT_EQ(Feature::Parse("robot:3").Evaluate(odom), 1.0);
}

TEST(Feature, RobotIdsAreIntegersAtLeastZero) {
  for (const char* bad : {"robot:", "robot:-1", "robot:x", "robot:1.5"}) {
    EXPECT_THROW(Feature::Parse(bad), InvalidArgumentError) << bad;
  }
  try {
    Feature::Parse("robot:-1");
  } catch (const InvalidArgumentError& e) {
    EXPECT_STREQ(e.what(), "feature \"robot:-1\": robot:N needs an id >= 0");
  }
  FactorFeatures f;
  EXPECT_THROW(f.Set("robot", -1.0), InvalidArgumentError);
  EXPECT_THROW(f.Set("robot", 1.5), InvalidArgumentError);
  EXPECT_NO_THROW(f.Set("robot", 0.0));
  const Factor bare =
      Factor::BearingRange(3, 8, -0.2, 4.0, DiagonalNoise::Isotropic(2, 1.0));
  try {
    Feature::Parse("robot:1").Evaluate(bare);
    FAIL() << "no robot carried";
  } catch (const InvalidArgumentError& e) {
    EXPECT_STREQ(e.what(),
                 "the model reads feature robot:1, but the bearing_range "
                 "factor on pose 8 carries no \"robot\"");
  }
}

// Both bias components, each with its own feature terms; the bearing
// factor's range bias does not touch a range factor's measurement.
TEST(FeatureModel, BearingRangeTakesABiasPerComponent) {
  ObservationModel m;
  m.Set(FactorType::kBearingRange, DiagonalNoise(Eigen::Vector2d(0.02, 0.1)));
  EXPECT_FALSE(m.Bias(FactorType::kBearingRange).has_value());
  m.SetBias(FactorType::kBearingRange, -0.05, 1);
  EXPECT_EQ(m.Bias(FactorType::kBearingRange, 0), 0.0);
  EXPECT_EQ(m.Bias(FactorType::kBearingRange, 1), -0.05);
  m.SetBias(FactorType::kBearingRange, 0.01, 0);
  EXPECT_THROW(m.SetBias(FactorType::kBearingRange, 0.1, 2),
               InvalidArgumentError);
  EXPECT_THROW(m.SetBias(FactorType::kRange, 0.1, 1), InvalidArgumentError);
  EXPECT_THROW(m.SetBias(FactorType::kOdom, 0.1), InvalidArgumentError);
  m.SetFeatureWeight(FactorType::kBearingRange, Quantity::kBias, 0,
                     Feature::Parse("robot:2"), 0.03);
  m.SetFeatureWeight(FactorType::kBearingRange, Quantity::kBias, 1,
                     Feature::Parse("range"), 0.01);
  m.SetFeatureWeight(FactorType::kBearingRange, Quantity::kSigma, 1,
                     Feature::Parse("range"), 0.1);
  EXPECT_THROW(m.SetFeatureWeight(FactorType::kBearingRange, Quantity::kBias, 2,
                                  Feature::Parse("range"), 0.01),
               InvalidArgumentError);
  EXPECT_THROW(m.SetFeatureWeight(FactorType::kRange, Quantity::kBias, 1,
                                  Feature::Parse("range"), 0.01),
               InvalidArgumentError);

  Factor f = Factor::BearingRangeToBeacon(0, 1, Vector2(4, 0), 0.1, 4.0,
                                          DiagonalNoise::Isotropic(2, 1.0));
  f.features.Set("robot", 2);
  m.Apply(f);
  EXPECT_DOUBLE_EQ(f.bias_component(0), 0.01 + 0.03);
  EXPECT_DOUBLE_EQ(f.bias_component(1), -0.05 + 0.01 * 4.0);
  EXPECT_DOUBLE_EQ(f.noise.sigmas()[0], 0.02);
  EXPECT_DOUBLE_EQ(f.noise.sigmas()[1], 0.1 * std::exp(0.1 * 4.0));
  EXPECT_EQ(f.z_xy, Vector2(0.1, 4.0)) << "the measurement is untouched";
  EXPECT_EQ(f.beacon_xy(), Vector2(4, 0));
  // e = (b + β_b − z_b, r + β_r − z_r) at the pose that sees the landmark
  // dead ahead at 4 m.
  const Vector3 e = FactorError(f, SE2(0, 0, 0), nullptr);
  EXPECT_NEAR(e[0], 0.04 - 0.1, 1e-15);
  EXPECT_NEAR(e[1], 0.04 - 0.05, 1e-15);

  ObservationModel r;
  r.Set(FactorType::kRange, kUnit1);
  r.SetBias(FactorType::kRange, 0.3);
  Factor range = Factor::Range(0, 1, Vector2(0, 0), 12.5, kUnit1);
  r.Apply(range);
  EXPECT_EQ(range.z_scalar, 12.5);
  EXPECT_EQ(range.bias, 0.3);
}

}  // namespace
}  // namespace sigmad
