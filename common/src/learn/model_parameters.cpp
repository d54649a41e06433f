#include "sigmad/learn/model_parameters.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "sigmad/error.h"
#include "sigmad/graph/factor_quantity.h"

namespace sigmad {

bool ParameterEntry::SameAs(const ParameterEntry& other) const {
  return type == other.type && quantity == other.quantity &&
         component == other.component && feature == other.feature;
}

void ModelParameters::Add(const ParameterEntry& entry) {
  if (FactorIsPrior(entry.type)) {
    throw InvalidArgumentError("prior sigmas are fixed, not learned");
  }
  if (entry.feature) {
    if (std::string problem = entry.feature->CheckType(entry.type);
        !problem.empty()) {
      throw InvalidArgumentError("learn: " + problem);
    }
  }
  entries_.push_back(entry);
  for (std::size_t i = 0; i + 1 < entries_.size(); ++i) {
    if (entries_[i].SameAs(entry)) {
      const std::string name = Name(size() - 1);
      entries_.pop_back();
      throw InvalidArgumentError("learn: " + name + " is listed twice");
    }
  }
}

void ModelParameters::AddSigmas(FactorType type,
                                const std::optional<Feature>& feature) {
  for (int d = 0; d < FactorDim(type); ++d) {
    Add({type, Quantity::kSigma, d, feature});
  }
}

void ModelParameters::AddBiases(FactorType type,
                                const std::optional<Feature>& feature) {
  for (int d = 0; d < FactorBiasDim(type); ++d) {
    Add({type, Quantity::kBias, d, feature});
  }
}

int ModelParameters::BiasComponent(FactorType type, const std::string& what) {
  if (FactorBiasDim(type) < 2) return -1;  // "bias" alone names it
  for (int d = 0; d < FactorBiasDim(type); ++d) {
    if (FactorBiasName(type, d) == what) return d;
  }
  return -1;
}

ModelParameters::ModelParameters(std::vector<FactorType> types) {
  if (types.empty()) {
    throw InvalidArgumentError("nothing to learn: no factor type given");
  }
  for (FactorType type : types) {
    if (Contains(type)) {
      throw InvalidArgumentError(std::string(FactorTypeName(type)) +
                                 " is listed twice");
    }
    AddSigmas(type);
  }
}

ModelParameters::ModelParameters(const std::vector<std::string>& learn,
                                 const ObservationModel& base)
    : base_(base) {
  if (learn.empty()) {
    throw InvalidArgumentError("nothing to learn: no parameter named");
  }
  for (const std::string& full : learn) {
    const std::size_t at = full.find('@');
    const std::string name = full.substr(0, at);
    std::optional<Feature> feature;
    if (at != std::string::npos) {
      try {
        feature = Feature::Parse(full.substr(at + 1));
      } catch (const InvalidArgumentError& e) {
        throw InvalidArgumentError("learn: " + full + ": " + e.what());
      }
    }
    const std::size_t dot = name.find('.');
    const std::optional<FactorType> type = ParseFactorType(name.substr(0, dot));
    if (dot == std::string::npos || !type) {
      throw InvalidArgumentError(
          "learn: \"" + full +
          "\" is not TYPE.QUANTITY[@FEATURE] (e.g. odom.sigma, range.bias, "
          "odom.scale, range.huber, odom.x@dist)");
    }
    const std::string what = name.substr(dot + 1);
    const std::string type_name(FactorTypeName(*type));
    const auto need = [&](bool ok, const std::string& why) {
      if (!ok) throw InvalidArgumentError("learn: " + full + ": " + why);
    };
    if (what == "sigma") {
      need(base.Has(*type), "the model has no " + type_name + " sigmas");
      AddSigmas(*type, feature);
    } else if (what == "bias") {
      need(FactorTakesBias(*type), type_name + " takes no bias");
      AddBiases(*type, feature);
    } else if (const int b = BiasComponent(*type, what); b >= 0) {
      Add({*type, Quantity::kBias, b, feature});
    } else if (what == "scale") {
      need(FactorTakesScale(*type), type_name + " takes no scale");
      Add({*type, Quantity::kScale, 0, feature});
    } else if (what == "robust" ||
               ParseRobustKind(what).value_or(RobustKind::kNone) !=
                   RobustKind::kNone) {
      const RobustKernel& kernel = base.Robust(*type);
      need(kernel.enabled(),
           "the model gives " + type_name + " no robust kernel to tune");
      need(what == "robust" || what == RobustKindName(kernel.kind),
           "the model's " + type_name + " kernel is " +
               std::string(RobustKindName(kernel.kind)));
      Add({*type, Quantity::kRobust, 0, feature});
    } else {
      int component = -1;
      for (int d = 0; d < FactorDim(*type); ++d) {
        if (FactorComponentName(*type, d) == what) component = d;
      }
      need(component >= 0, "unknown quantity \"" + what +
                               "\" (sigma, a component, bias, scale, or "
                               "the kernel's name)");
      need(base.Has(*type), "the model has no " + type_name + " sigmas");
      Add({*type, Quantity::kSigma, component, feature});
    }
  }
}

ModelParameters ModelParameters::ForTrajectories(
    std::span<const Trajectory> runs) {
  std::vector<FactorType> present;
  for (FactorType type : kAllFactorTypes) {
    if (FactorIsPrior(type)) continue;
    const bool used = std::any_of(runs.begin(), runs.end(), [&](const auto& t) {
      return std::any_of(t.factors().begin(), t.factors().end(),
                         [&](const Factor& f) { return f.type == type; });
    });
    if (used) present.push_back(type);
  }
  return ModelParameters(present);
}

ModelParameters ModelParameters::ForTrajectories(
    std::span<const Trajectory> runs, const ObservationModel& base) {
  ModelParameters out = ForTrajectories(runs);
  out.base_ = base;
  for (FactorType type : kAllFactorTypes) {
    if (!out.Contains(type)) continue;
    if (base.Bias(type)) out.AddBiases(type);
    if (base.Scale(type)) out.Add({type, Quantity::kScale, 0, std::nullopt});
    out.AddFeatureWeights(type, base);
  }
  return out;
}

void ModelParameters::AddFeatureWeights(FactorType type,
                                        const ObservationModel& base) {
  const auto add = [&](Quantity q, int component) {
    for (const FeatureWeight& term : base.Features(type, q, component)) {
      Add({type, q, component, term.feature});
    }
  };
  for (int d = 0; d < FactorDim(type); ++d) add(Quantity::kSigma, d);
  if (base.Bias(type)) {
    for (int d = 0; d < FactorBiasDim(type); ++d) add(Quantity::kBias, d);
  }
  if (base.Scale(type)) add(Quantity::kScale, 0);
}

ModelParameters ModelParameters::ForLearning(
    const std::vector<std::string>& learn, std::span<const Trajectory> runs,
    const ObservationModel& base) {
  return learn.empty() ? ForTrajectories(runs, base)
                       : ModelParameters(learn, base);
}

std::string ModelParameters::Name(int k) const {
  const ParameterEntry& e = entries_[k];
  std::string name(FactorTypeName(e.type));
  name += '.';
  switch (e.quantity) {
    case Quantity::kSigma:
      name += FactorComponentName(e.type, e.component);
      break;
    case Quantity::kRobust:
      name += RobustKindName(base_.Robust(e.type).kind);
      break;
    case Quantity::kBias:
      name += FactorBiasName(e.type, e.component);
      break;
    default:
      name += QuantityName(e.quantity);
  }
  if (e.feature) name += "@" + e.feature->name();
  return name;
}

bool ModelParameters::HasWeights() const {
  return std::any_of(entries_.begin(), entries_.end(),
                     [](auto& e) { return e.feature.has_value(); });
}

double ModelParameters::Chain(int k, const Factor& factor,
                              const Eigen::VectorXd& theta) const {
  const ParameterEntry& e = entries_[k];
  if (e.type != factor.type) return 0.0;
  const double q = FactorQuantity(factor, e.quantity, e.component);  // q(z)
  const bool log_linear = LogLinear(e.quantity);
  if (!e.feature) return log_linear ? q / theta[k] : 1.0;
  const double f = e.feature->Evaluate(factor);
  return log_linear ? q * f : f;
}

ModelParameters ModelParameters::Sigmas(const ObservationModel& base) const {
  ModelParameters out;
  out.base_ = base;
  for (const ParameterEntry& e : entries_) {
    if (e.quantity == Quantity::kSigma && !e.feature) out.entries_.push_back(e);
  }
  if (out.entries_.empty()) {
    throw InvalidArgumentError("nothing to learn: no sigma among " +
                               std::to_string(entries_.size()) + " parameters");
  }
  return out;
}

bool ModelParameters::Contains(FactorType type) const {
  const auto n = std::count_if(entries_.begin(), entries_.end(), [&](auto& e) {
    return e.type == type && e.quantity == Quantity::kSigma && !e.feature;
  });
  return n == FactorDim(type);
}

bool ModelParameters::SigmasOnly() const {
  return std::all_of(entries_.begin(), entries_.end(), [](auto& e) {
    return e.quantity == Quantity::kSigma && !e.feature;
  });
}

double ModelParameters::Step(int k, double theta_k, double relative) const {
  const double step = relative * std::abs(theta_k);
  return Positive(k) ? step : std::max(step, relative);
}

Eigen::VectorXd ModelParameters::ToVector(const ObservationModel& model) const {
  Eigen::VectorXd theta(size());
  for (int k = 0; k < size(); ++k) {
    const ParameterEntry& e = entries_[k];
    if (e.feature) {  // a model without the term has weight 0
      theta[k] =
          model.FeatureWeightOf(e.type, e.quantity, e.component, *e.feature);
      continue;
    }
    switch (e.quantity) {
      case Quantity::kSigma:
        theta[k] = model.Get(e.type).sigmas()[e.component];
        break;
      case Quantity::kBias:  // a model without one has bias 0 ...
        theta[k] = model.Bias(e.type, e.component).value_or(0.0);
        break;
      case Quantity::kScale:  // ... and scale 1
        theta[k] = model.Scale(e.type).value_or(1.0);
        break;
      case Quantity::kRobust:
        if (!model.Robust(e.type).enabled()) {
          throw NotFoundError("the model has no " +
                              std::string(FactorTypeName(e.type)) +
                              " robust kernel");
        }
        theta[k] = model.Robust(e.type).c;
        break;
    }
  }
  return theta;
}

ObservationModel ModelParameters::ToModel(const Eigen::VectorXd& theta) const {
  if (theta.size() != size()) {
    throw InvalidArgumentError("expected " + std::to_string(size()) +
                               " parameters, got " +
                               std::to_string(theta.size()));
  }
  ObservationModel model = base_;
  std::array<Eigen::VectorXd, kNumFactorTypes> sigmas;
  for (int k = 0; k < size(); ++k) {
    const ParameterEntry& e = entries_[k];
    const bool ok = std::isfinite(theta[k]) && (!Positive(k) || theta[k] > 0);
    if (!ok) {
      std::ostringstream out;
      out << Name(k) << " must be finite" << (Positive(k) ? " and > 0" : "")
          << ", got " << theta[k];
      throw InvalidArgumentError(out.str());
    }
    if (e.feature) {
      model.SetFeatureWeight(e.type, e.quantity, e.component, *e.feature,
                             theta[k]);
      continue;
    }
    switch (e.quantity) {
      case Quantity::kSigma: {
        Eigen::VectorXd& s = sigmas[static_cast<int>(e.type)];
        if (s.size() == 0) {
          s = base_.Has(e.type) ? base_.Get(e.type).SigmasVector()
                                : Eigen::VectorXd::Ones(FactorDim(e.type));
        }
        s[e.component] = theta[k];
        break;
      }
      case Quantity::kBias:
        model.SetBias(e.type, theta[k], e.component);
        break;
      case Quantity::kScale:
        model.SetScale(e.type, theta[k]);
        break;
      case Quantity::kRobust:
        model.SetRobust(
            e.type, RobustKernel::Make(base_.Robust(e.type).kind, theta[k]));
        break;
    }
  }
  for (FactorType type : kAllFactorTypes) {
    const Eigen::VectorXd& s = sigmas[static_cast<int>(type)];
    if (s.size() > 0) model.Set(type, DiagonalNoise(s));
  }
  return model;
}

}  // namespace sigmad
