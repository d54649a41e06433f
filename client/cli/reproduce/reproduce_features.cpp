#include "cli/reproduce/reproduce_features.h"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <iostream>
#include <nlohmann/json.hpp>

#include "cli/reproduce/feature_bound.h"
#include "cli/reproduce/reproduce_rows.h"
#include "sigmad/data/nav2d.h"
#include "sigmad/learn/mle.h"
#include "sigmad/learn/trainer.h"

namespace sigmad::cli {
namespace {

using nlohmann::json;

// φ of the feature model: every sigma's σ₀ and its weights on the
// features that generate the noise.
const std::vector<std::string> kFeatureLearn = {"odom.sigma", "odom.sigma@dist",
                                                "odom.sigma@turn", "gps.sigma",
                                                "gps.sigma@quality"};
const std::vector<std::string> kPlainLearn = {"odom.sigma", "gps.sigma"};

// κ of the prior κ‖T(θ) − T(θ_mle)‖² every learned row carries (T = log for
// σ₀, identity for a weight): sigmactl learn's default (--mle-prior 10).
// Measured on h1, 3 seeds, test RMSE_t of features-fd over the oracle's:
// κ = 0 +10 % / +13 % / +9 % (one seed's smoother became indeterminate as
// σ_y₀ and its dist weight drifted apart along a direction the loss hardly
// sees), 0.01 +7 %, 0.1 +5 %, 1 +1-3 %, 3 +0.3-1.6 %, 10 +0-0.8 %.
constexpr double kAnchor = 10.0;

struct Row {
  std::string model;
  ObservationModel learned;
  ModelEvaluation test;
  double time_per_iteration_s = 0.0;
};

struct SeedResult {
  std::uint64_t seed = 0;
  Dataset train, test;
  std::vector<Row> rows;
};

Dataset Generate(const FeatureReproduceFlags& flags, std::uint64_t seed,
                 bool train) {
  Nav2dOptions o = Nav2dOptions::Preset("h1");
  o.trajectories = train ? flags.train_trajectories : flags.test_trajectories;
  o.steps = train ? flags.train_steps : flags.test_steps;
  // The test set follows its training set's seed, far from any other.
  o.seed = train ? seed : seed + 1000003;
  return GenerateNav2d(o);
}

// Where learning starts: the homoscedastic maximum-likelihood sigmas, no
// feature term (w = 0).
ObservationModel PlainStart(const Dataset& train) {
  ObservationModel unit;
  unit.Set(FactorType::kOdom, DiagonalNoise(Eigen::Vector3d::Ones()));
  unit.Set(FactorType::kGps, DiagonalNoise(Eigen::Vector3d::Ones()));
  return MaximumLikelihoodModel(train.trajectories,
                                ModelParameters(kPlainLearn, unit));
}

Row Learned(const std::string& name, LearnMethod method,
            const std::vector<std::string>& learn, const Dataset& train,
            const FeatureReproduceFlags& flags, ThreadPool& pool) {
  TrainerOptions options;
  options.method = method;
  options.iterations = flags.iterations;
  options.learn = learn;
  options.anchor_weight = kAnchor;
  // ift assumes a converged x̂: both learners polish alike.
  options.gradient.polish_iterations = 3;
  Trainer trainer(options, pool);
  const TrainerSummary s = trainer.Train(train.trajectories, PlainStart(train));
  // The tracking loss fixes the sigmas up to one common factor; the
  // maximum-likelihood rescale fixes it (TrainerSummary::rescaled).
  Row row{name, s.rescaled, {}, s.median_iteration_s};
  return row;
}

std::vector<Row> Rows(const Dataset& train, const FeatureReproduceFlags& flags,
                      ThreadPool& pool) {
  std::vector<Row> rows;
  rows.push_back({"oracle", train.generating_model, {}, 0.0});
  rows.push_back({"mle-features",
                  MaximumLikelihoodModel(
                      train.trajectories,
                      ModelParameters(kFeatureLearn, PlainStart(train))),
                  {},
                  0.0});
  rows.push_back(Learned("homoscedastic-fd", LearnMethod::kFd, kPlainLearn,
                         train, flags, pool));
  rows.push_back(Learned("features-fd", LearnMethod::kFd, kFeatureLearn, train,
                         flags, pool));
  rows.push_back(Learned("features-ift", LearnMethod::kIft, kFeatureLearn,
                         train, flags, pool));
  return rows;
}

// φ by name, over the feature model's entries (w = 0 where a model has
// no term).
json Phi(const ObservationModel& model) {
  const ModelParameters phi(kFeatureLearn, model);
  const Eigen::VectorXd v = phi.ToVector(model);
  json out = json::object();
  for (int k = 0; k < phi.size(); ++k) out[phi.Name(k)] = v[k];
  return out;
}

json SeedJson(const SeedResult& r) {
  json rows = json::array();
  for (const Row& row : r.rows) {
    rows.push_back({{"model", row.model},
                    {"test",
                     {{"rmse_t", row.test.smoothed.rmse_t},
                      {"rmse_r", row.test.smoothed.rmse_r},
                      {"online_rmse_t", row.test.online.rmse_t}}},
                    {"phi", Phi(row.learned)},
                    {"time_per_iteration_s", row.time_per_iteration_s}});
  }
  return {{"seed", r.seed}, {"rows", rows}};
}

// The acceptance figures of one seed: the largest relative error of a
// learned φ coefficient against the oracle's, and RMSE_t ratios.
json Checks(const SeedResult& r) {
  const ModelParameters phi(kFeatureLearn, r.rows[0].learned);
  const Eigen::VectorXd truth = phi.ToVector(r.rows[0].learned);
  const double oracle = r.rows[0].test.smoothed.rmse_t;
  const double plain = r.rows[2].test.smoothed.rmse_t;
  json out = json::object();
  for (const Row& row : r.rows) {
    if (row.model == "oracle" || row.model == "homoscedastic-fd") continue;
    const Eigen::VectorXd v = phi.ToVector(row.learned);
    const double worst =
        ((v - truth).cwiseAbs().array() / truth.cwiseAbs().array()).maxCoeff();
    out[row.model] = {{"max_phi_relative_error", worst},
                      {"rmse_t_over_oracle", row.test.smoothed.rmse_t / oracle},
                      {"rmse_t_gain_over_homoscedastic",
                       1.0 - row.test.smoothed.rmse_t / plain}};
  }
  // What any estimator can do on this training set: the Cramér-Rao bound
  // at the generating φ (feature_bound.h).
  const FeatureBoundSummary bound = FeatureModelBound(
      r.train, r.rows[0].learned,
      {{"odom", {"dist", "turn"}}, {"gps", {"quality"}}}, 0.1, 20000, r.seed);
  out["cramer-rao"] = {
      {"relative_std", bound.relative_std},
      {"p_every_coefficient_within_10_percent", bound.p_all_within},
      {"median_max_phi_relative_error", bound.median_largest_error}};
  return out;
}

void PrintSeed(const SeedResult& r) {
  std::cout << "seed " << r.seed << ": train " << r.train.trajectories.size()
            << " x " << r.train.trajectories[0].num_steps() << ", test "
            << r.test.trajectories.size() << " x "
            << r.test.trajectories[0].num_steps() << " (nav2d h1)\n";
  std::cout << "  " << std::left << std::setw(18) << "model" << std::right
            << std::setw(10) << "rmse_t" << std::setw(10) << "rmse_r"
            << std::setw(12) << "s/iter"
            << "\n";
  for (const Row& row : r.rows) {
    std::cout << "  " << std::left << std::setw(18) << row.model << std::right
              << std::fixed << std::setprecision(4) << std::setw(10)
              << row.test.smoothed.rmse_t << std::setw(10)
              << row.test.smoothed.rmse_r << std::setw(12)
              << row.time_per_iteration_s << "\n";
  }
  std::cout.unsetf(std::ios::fixed);
  std::cout << "  phi (oracle first):\n";
  for (const Row& row : r.rows) {
    std::cout << "    " << std::left << std::setw(18) << row.model
              << Phi(row.learned).dump() << "\n";
  }
  std::cout << "  checks: " << Checks(r).dump() << "\n\n";
}

}  // namespace

int RunReproduceFeatures(const FeatureReproduceFlags& flags) {
  const int threads = ReproduceThreads(flags.threads);
  ThreadPool pool(threads);
  json seeds = json::array();
  for (std::uint64_t seed : flags.seeds) {
    SeedResult r;
    r.seed = seed;
    r.train = Generate(flags, seed, true);
    r.test = Generate(flags, seed, false);
    r.rows = Rows(r.train, flags, pool);
    for (Row& row : r.rows) {
      row.test =
          EvaluateModel(r.test.trajectories, row.learned, Isam2Options{}, pool);
    }
    if (!flags.json) PrintSeed(r);
    json s = SeedJson(r);
    s["checks"] = Checks(r);
    seeds.push_back(std::move(s));
  }
  if (flags.json) std::cout << json{{"seeds", seeds}}.dump() << "\n";
  return 0;
}

}  // namespace sigmad::cli
