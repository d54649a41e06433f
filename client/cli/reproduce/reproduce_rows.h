// The machinery the real-data reproductions share (`reproduce --plaza`,
// `reproduce --mrclam`): a row of their tables (a model, how it was learned
// and its accuracy on each test set), learning one through the smoother
// with the polished replays both use, its parameters by name, and the
// pieces of their outputs.
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <span>
#include <string>
#include <vector>

#include "cli/output/progress_bar.h"
#include "cli/plot/svg_plot.h"
#include "sigmad/learn/trainer.h"
#include "sigmad/lie/se2.h"

namespace sigmad::cli {

// Full relinearizations of the smoother after each replay in training
// (TrainerOptions::gradient.polish_iterations), so that x̂ is the optimum
// the implicit-function gradient assumes; measured on Plaza, unpolished
// fluid relinearization left ift at 1.03 m and fd at 0.64 m on held-out
// Plaza1, polished both reach 0.54 m. Test accuracy is always the plain
// iSAM2's.
inline constexpr int kReproducePolish = 3;

struct ReproduceRow {
  ReproduceRow(std::string name, ObservationModel m)
      : model(std::move(name)), learned(m), rescaled(std::move(m)) {}

  std::string model;
  ObservationModel learned;
  // The trainer's maximum-likelihood rescale of `learned` (its model file's
  // "rescaled"); `learned` itself for a row that ran no trainer.
  ObservationModel rescaled;
  double scale = 1.0;
  nlohmann::json parameters = nlohmann::json::object();
  double time_per_iteration_s = 0.0;
  int iterations = 0;
  std::string note;
  nlohmann::json results = nlohmann::json::object();  // by test set
};

// What a learned row learns, from where, on which loss.
struct RowRecipe {
  std::vector<std::string> learn;
  ObservationModel start;
  LossMode loss = LossMode::kSmoothed;
  // κ of the prior κ‖T(θ) − T(θ_mle)‖² (TrainerOptions::anchor_weight); 0:
  // the paper's plain loss.
  double anchor_weight = 0.0;
};

// `method` through the smoother (polished kReproducePolish times) for
// `iterations` LM steps from the recipe's start; the bar's status names
// the iteration.
ReproduceRow LearnRow(const std::string& name, LearnMethod method,
                      int iterations, const RowRecipe& recipe,
                      std::span<const Trajectory> train, ThreadPool& pool,
                      ProgressBar& bar);

// The recipe's entries by the closed-form maximum likelihood
// (MaximumLikelihoodModel); the note names those it keeps at the start.
ReproduceRow MleRow(const std::string& name, const RowRecipe& recipe,
                    std::span<const Trajectory> train);

// θ by name: the entries of `learn` (a kernel's threshold "T.huber" under
// the name of the model's kernel), w = 0 where the model has no such term.
nlohmann::json ParametersJson(const ObservationModel& m,
                              const std::vector<std::string>& learn);

// The row as the --json forms print it: {model, parameters,
// time_per_iteration_s, iterations, note} and each test set's results.
nlohmann::json RowJson(const ReproduceRow& r);

// The trajectories without their factors of `type`: dead reckoning's.
std::vector<Trajectory> WithoutFactors(const std::vector<Trajectory>& runs,
                                       FactorType type);

// The x, y of `poses` as a line.
Series PoseSeries(const std::string& label, std::span<const SE2> poses,
                  const char* color);

// The worker threads: `requested` when > 0, else every core.
int ReproduceThreads(int requested);

// Throws IoError when it cannot.
void WriteText(const std::filesystem::path& path, const std::string& text);

}  // namespace sigmad::cli
