#include "update_result.h"

#include <gtest/gtest.h>

#include <bit>
#include <cstdint>
#include <limits>
#include <random>

#include "sigmad/proto/dispatcher.h"
#include "sigmad/proto/factor_json.h"
#include "update_result_dom.h"

namespace sigmad::server {
namespace {

using nlohmann::json;

TEST(UpdateResultTest, IsTheDomWrittenByDumpLine) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> coordinate(-1e4, 1e4);
  std::uniform_real_distribution<double> angle(-3.2, 3.2);
  std::uniform_int_distribution<int> count(0, 5);
  for (int i = 0; i < 2000; ++i) {
    UpdateOutcome outcome;
    const int poses = i == 0 ? 0 : count(rng);
    for (int k = 0; k < poses; ++k) {
      const double x = k == 0 ? 0.0 : coordinate(rng);
      const double y = k == 1 ? -0.0 : coordinate(rng) * 1e-7;
      outcome.estimate.push_back(
          {rng() % 1000000, PoseFromXyTheta(x, y, angle(rng))});
    }
    outcome.poses = rng() % 100000;
    outcome.factors =
        i == 1 ? std::numeric_limits<std::size_t>::max() : rng() % 200000;
    outcome.updates = count(rng);
    outcome.variables_reeliminated = count(rng) * 100;
    outcome.cliques_recomputed = count(rng);
    outcome.variables_relinearized = i == 2 ? -1 : count(rng);
    const double us = i % 3 == 0   ? static_cast<double>(count(rng))
                      : i % 3 == 1 ? coordinate(rng) * 1e-3
                                   : std::bit_cast<double>(rng());
    EXPECT_EQ(UpdateResultText(outcome, us),
              DumpLine(test_util::UpdateResultDom(outcome, us)));
  }
}

}  // namespace
}  // namespace sigmad::server
