#include "sigmad/learn/model_parameters.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "sigmad/error.h"

namespace sigmad {

const char* QuantityName(Quantity quantity) {
  switch (quantity) {
    case Quantity::kSigma:
      return "sigma";
    case Quantity::kBias:
      return "bias";
    case Quantity::kScale:
      return "scale";
    case Quantity::kRobust:
      return "robust";
  }
  return "unknown";
}

void ModelParameters::Add(const ParameterEntry& entry) {
  const std::string type(FactorTypeName(entry.type));
  if (entry.type == FactorType::kPrior) {
    throw InvalidArgumentError("prior sigmas are fixed, not learned");
  }
  for (const ParameterEntry& e : entries_) {
    if (e.type == entry.type && e.quantity == entry.quantity &&
        e.component == entry.component) {
      throw InvalidArgumentError(type + "." + QuantityName(entry.quantity) +
                                 " is listed twice");
    }
  }
  entries_.push_back(entry);
}

void ModelParameters::AddSigmas(FactorType type) {
  for (int d = 0; d < FactorDim(type); ++d) Add({type, Quantity::kSigma, d});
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
  for (const std::string& name : learn) {
    const std::size_t dot = name.find('.');
    const std::optional<FactorType> type = ParseFactorType(name.substr(0, dot));
    if (dot == std::string::npos || !type) {
      throw InvalidArgumentError(
          "learn: \"" + name +
          "\" is not TYPE.QUANTITY (e.g. odom.sigma, range.bias, "
          "odom.scale, range.huber)");
    }
    const std::string what = name.substr(dot + 1);
    const std::string type_name(FactorTypeName(*type));
    const auto need = [&](bool ok, const std::string& why) {
      if (!ok) throw InvalidArgumentError("learn: " + name + ": " + why);
    };
    if (what == "sigma") {
      need(base.Has(*type), "the model has no " + type_name + " sigmas");
      AddSigmas(*type);
    } else if (what == "bias") {
      need(FactorTakesBias(*type), type_name + " takes no bias");
      Add({*type, Quantity::kBias, 0});
    } else if (what == "scale") {
      need(FactorTakesScale(*type), type_name + " takes no scale");
      Add({*type, Quantity::kScale, 0});
    } else if (what == "robust" ||
               ParseRobustKind(what).value_or(RobustKind::kNone) !=
                   RobustKind::kNone) {
      const RobustKernel& kernel = base.Robust(*type);
      need(kernel.enabled(),
           "the model gives " + type_name + " no robust kernel to tune");
      need(what == "robust" || what == RobustKindName(kernel.kind),
           "the model's " + type_name + " kernel is " +
               std::string(RobustKindName(kernel.kind)));
      Add({*type, Quantity::kRobust, 0});
    } else {
      int component = -1;
      for (int d = 0; d < FactorDim(*type); ++d) {
        if (FactorComponentName(*type, d) == what) component = d;
      }
      need(component >= 0, "unknown quantity \"" + what +
                               "\" (sigma, a component, bias, scale, or "
                               "the kernel's name)");
      need(base.Has(*type), "the model has no " + type_name + " sigmas");
      Add({*type, Quantity::kSigma, component});
    }
  }
}

ModelParameters ModelParameters::ForTrajectories(
    std::span<const Trajectory> runs) {
  std::vector<FactorType> present;
  for (FactorType type : kAllFactorTypes) {
    if (type == FactorType::kPrior) continue;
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
    if (base.Bias(type)) out.Add({type, Quantity::kBias, 0});
    if (base.Scale(type)) out.Add({type, Quantity::kScale, 0});
  }
  return out;
}

ModelParameters ModelParameters::ForLearning(
    const std::vector<std::string>& learn, std::span<const Trajectory> runs,
    const ObservationModel& base) {
  return learn.empty() ? ForTrajectories(runs, base)
                       : ModelParameters(learn, base);
}

std::string ModelParameters::Name(int k) const {
  const ParameterEntry& e = entries_[k];
  const std::string type(FactorTypeName(e.type));
  switch (e.quantity) {
    case Quantity::kSigma:
      return type + "." + std::string(FactorComponentName(e.type, e.component));
    case Quantity::kRobust:
      return type + "." +
             std::string(RobustKindName(base_.Robust(e.type).kind));
    default:
      return type + "." + QuantityName(e.quantity);
  }
}

ModelParameters ModelParameters::Sigmas(const ObservationModel& base) const {
  ModelParameters out;
  out.base_ = base;
  for (const ParameterEntry& e : entries_) {
    if (e.quantity == Quantity::kSigma) out.entries_.push_back(e);
  }
  if (out.entries_.empty()) {
    throw InvalidArgumentError("nothing to learn: no sigma among " +
                               std::to_string(entries_.size()) + " parameters");
  }
  return out;
}

bool ModelParameters::Contains(FactorType type) const {
  const auto n = std::count_if(entries_.begin(), entries_.end(), [&](auto& e) {
    return e.type == type && e.quantity == Quantity::kSigma;
  });
  return n == FactorDim(type);
}

bool ModelParameters::SigmasOnly() const {
  return std::all_of(entries_.begin(), entries_.end(),
                     [](auto& e) { return e.quantity == Quantity::kSigma; });
}

double ModelParameters::Step(int k, double theta_k, double relative) const {
  const double step = relative * std::abs(theta_k);
  return Positive(k) ? step : std::max(step, relative);
}

Eigen::VectorXd ModelParameters::ToVector(const ObservationModel& model) const {
  Eigen::VectorXd theta(size());
  for (int k = 0; k < size(); ++k) {
    const ParameterEntry& e = entries_[k];
    switch (e.quantity) {
      case Quantity::kSigma:
        theta[k] = model.Get(e.type).sigmas()[e.component];
        break;
      case Quantity::kBias:  // a model without one has bias 0 ...
        theta[k] = model.Bias(e.type).value_or(0.0);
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
        model.SetBias(e.type, theta[k]);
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
