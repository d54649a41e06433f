#include "sigmad/graph/factor_quantity.h"

namespace sigmad {

double FactorQuantity(const Factor& factor, Quantity quantity, int component) {
  switch (quantity) {
    case Quantity::kSigma:
      return factor.noise.sigmas()[component];
    case Quantity::kBias:
      return factor.bias_component(component);
    case Quantity::kScale:
      return factor.scale;
    case Quantity::kRobust:
      return factor.robust().c;
  }
  return 0.0;
}

}  // namespace sigmad
