// How sigmactl prints a model: plain models on one line as before, feature
// models one formula a line.
#include "cli/output/model_text.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <string>

#include "sigmad/error.h"
#include "sigmad/proto/model_json.h"

namespace sigmad::cli {
namespace {

using nlohmann::json;

TEST(ModelTextTest, APlainModelIsOneLineOfNumbers) {
  const json model = json::parse(R"({"odom": [0.1, 0.1, 0.1],
                                     "gps": [1.23456, 1, 0.1]})");
  EXPECT_FALSE(HasFeatureModel(model));
  EXPECT_EQ(ModelText("sigmas     ", model),
            "sigmas       gps (1.235 1 0.1)  odom (0.1 0.1 0.1)\n");
  // Corrections without features as `learn` prints them, not as JSON.
  const json range = json::parse(R"({"range": {"sigma": [1.2], "bias": 2.8}})");
  EXPECT_FALSE(HasFeatureModel(range));
  EXPECT_EQ(ModelText("at ", range), "at   range (1.2, bias 2.8)\n");
  const json plaza = json::parse(R"({
      "odom": {"sigma": [0.05, 0.01, 0.1], "scale": 1.0},
      "range": {"sigma": [100.0], "bias": 2.81234,
                "robust": {"kernel": "tukey", "c": 15.0}}})");
  EXPECT_EQ(ModelText("learned     ", plaza),
            "learned       odom (0.05 0.01 0.1, scale 1)  range (100, bias "
            "2.812, tukey 15)\n");
}

TEST(ModelTextTest, SigmasTextAndWhatAStartFromOnesLeavesOut) {
  const ObservationModel plain = ObservationModelFromJson(
      json::parse(R"({"odom": [0.1, 0.1, 0.1], "gps": [1, 1, 0.1]})"), "m");
  // Eigen's aligned columns, as learn has always printed them.
  EXPECT_EQ(SigmasText(plain), "odom (0.1 0.1 0.1)  gps (  1   1 0.1)");
  EXPECT_EQ(BeyondSigmas(plain), "");
  const ObservationModel plaza =
      ObservationModelFromJson(json::parse(R"({"odom": [0.05, 0.01, 0.1],
                      "range": {"sigma": [100], "bias": 0.5,
                                "robust": {"kernel": "tukey", "c": 15}}})"),
                               "m");
  EXPECT_EQ(SigmasText(plaza),
            "odom (0.05 0.01  0.1)  range (100, bias 0.5, tukey 15)");
  EXPECT_EQ(BeyondSigmas(plaza), "range bias, range tukey kernel");
}

TEST(ModelTextTest, AFeatureModelPrintsEachQuantitysFormula) {
  const json model = json::parse(R"({
      "gps": [1, 1, 0.1],
      "odom": {"sigma": [0.02, 0.02, 0.01], "scale": 1.0123456,
               "features": {"x": {"dist": 1, "turn": 4},
                            "theta": {"turn": -0.123456}}},
      "range": {"sigma": [0.3], "bias": 0.1,
                "features": {"bias": {"range": 0.01}}}})");
  EXPECT_TRUE(HasFeatureModel(model));
  EXPECT_EQ(ModelText("sigmas     ", model),
            "sigmas       gps      (1 1 0.1)\n"
            "             odom     σ_x = 0.02 · exp(1 · dist + 4 · turn)\n"
            "                      σ_y = 0.02\n"
            "                      σ_θ = 0.01 · exp(-0.1235 · turn)\n"
            "                      s = 1.012\n"
            "             range    σ = 0.3\n"
            "                      β = 0.1 + 0.01 · range\n");
}

TEST(ModelTextTest, ABadFeatureModelIsAParseError) {
  const json model = json::parse(R"({
      "gps": {"sigma": [1, 1, 0.1], "features": {"x": {"dist": 1}}}})");
  EXPECT_THROW(ModelText("sigmas ", model), ParseError);
}

}  // namespace
}  // namespace sigmad::cli
