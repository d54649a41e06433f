// How sigmactl prints a model: plain models on one line as before, feature
// models one formula a line.
#include "cli/output/model_text.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <string>

#include "sigmad/error.h"

namespace sigmad::cli {
namespace {

using nlohmann::json;

TEST(ModelTextTest, APlainModelIsOneLineOfNumbers) {
  const json model = json::parse(R"({"odom": [0.1, 0.1, 0.1],
                                     "gps": [1.23456, 1, 0.1]})");
  EXPECT_FALSE(HasFeatureModel(model));
  EXPECT_EQ(ModelText("sigmas     ", model),
            "sigmas       gps (1.235 1 0.1)  odom (0.1 0.1 0.1)\n");
  // Corrections without features print as their JSON, as before.
  const json range = json::parse(R"({"range": {"sigma": [1.2], "bias": 2.8}})");
  EXPECT_FALSE(HasFeatureModel(range));
  EXPECT_EQ(ModelText("at ", range),
            "at   range {\"bias\":2.8,\"sigma\":[1.2]}\n");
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
