#include "cli/reproduce/mrclam_recipes.h"

#include <cmath>

#include "sigmad/data/mrclam_dataset.h"

namespace sigmad::cli {

RowRecipe MrclamPlainRecipe(LossMode loss) {
  return {{"odom.sigma", "bearing_range.sigma"},
          MrclamDatasetOptions::HandModel(),
          loss,
          kMrclamAnchor};
}

RowRecipe MrclamFeatureRecipe(LossMode loss) {
  ObservationModel m = MrclamDatasetOptions::HandModel();
  m.Set(FactorType::kOdom,
        DiagonalNoise(m.Get(FactorType::kOdom).SigmasVector() /
                      std::sqrt(kMrclamHandDt)));
  for (int d = 0; d < 3; ++d) {
    m.SetFeatureWeight(FactorType::kOdom, Quantity::kSigma, d,
                       Feature::Parse("log_dt"), 0.5);
  }
  m.SetBias(FactorType::kBearingRange, 0.0, 0);
  m.SetBias(FactorType::kBearingRange, 0.0, 1);
  m.SetRobust(FactorType::kBearingRange,
              RobustKernel::Make(RobustKind::kCauchy, 3.0));
  return {{"odom.sigma", "odom.sigma@v", "bearing_range.sigma",
           "bearing_range.range@range", "bearing_range.bias",
           "bearing_range.bias_bearing@robot:2",
           "bearing_range.bias_bearing@robot:3", "bearing_range.robust"},
          m,
          loss,
          kMrclamAnchor};
}

}  // namespace sigmad::cli
