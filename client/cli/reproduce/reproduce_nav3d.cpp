#include "cli/reproduce/reproduce_nav3d.h"

#include <filesystem>
#include <iomanip>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <vector>

#include "cli/files/learning_run.h"
#include "cli/output/progress_bar.h"
#include "cli/reproduce/reproduce_rows.h"
#include "sigmad/data/nav3d.h"

namespace sigmad::cli {
namespace {

using nlohmann::json;

struct Recipe {
  std::string name;
  LearnMethod method;
  Optimizer optimizer;
  double anchor_weight;  // κ of the prior toward the mle
};

// The rows: Table I's (reproduce_command.cpp) but the paper's plain
// gradient descent, which is Table I's own column.
std::vector<Recipe> Recipes() {
  return {{"oracle", LearnMethod::kOracle, Optimizer::kLevenbergMarquardt, 0},
          {"mle", LearnMethod::kMle, Optimizer::kLevenbergMarquardt, 0},
          {"fd", LearnMethod::kFd, Optimizer::kLevenbergMarquardt, 10.0},
          {"ift", LearnMethod::kIft, Optimizer::kLevenbergMarquardt, 10.0},
          {"leo", LearnMethod::kLeo, Optimizer::kAdam, 0}};
}

Dataset Generate(const std::string& preset, int n, int steps,
                 std::uint64_t seed) {
  Nav3dOptions o = Nav3dOptions::Preset(preset);
  o.trajectories = n;
  o.steps = steps;
  o.seed = seed;
  return GenerateNav3d(o);
}

struct Row {
  std::string model;
  LearningRun run;
};

json SigmasJson(const ObservationModel& model) {
  json out = json::object();
  for (FactorType type : {FactorType::kOdom3, FactorType::kGps3}) {
    if (!model.Has(type)) continue;
    out[std::string(FactorTypeName(type))] = model.Get(type).SigmasVector();
  }
  return out;
}

std::string Fixed(double v, int digits) {
  std::ostringstream out;
  out << std::fixed << std::setprecision(digits) << v;
  return out.str();
}

void PrintTable(const std::string& preset, const Nav3dReproduceFlags& flags,
                const Nav2dMisspecification& m, const std::vector<Row>& rows) {
  std::cout << "\n"
            << preset << ": " << flags.train_trajectories
            << " training trajectories x " << flags.train_steps << " steps, "
            << flags.test_trajectories << " test trajectories x "
            << flags.test_steps << " steps, initial sigmas all 1\n";
  if (!m.IsNone()) {
    std::cout << "misspecified: odometry translation x "
              << 1.0 + m.odom_scale_bias << ", yaw turned "
              << m.odom_heading_drift << " rad a step; gps noise AR(1) rho "
              << m.gps_correlation << ", Student-t nu " << m.gps_outlier_dof
              << "\n";
  }
  std::cout << std::left << std::setw(8) << "model" << std::right
            << std::setw(12) << "iterations" << std::setw(10) << "ms/iter"
            << std::setw(12) << "test rmse_t" << std::setw(12) << "rmse_r"
            << std::setw(12) << "online_t"
            << "  sigmas odom3 | gps3\n";
  for (const Row& r : rows) {
    const TrajectoryErrors& s = r.run.test->smoothed;
    std::cout << std::left << std::setw(8) << r.model << std::right
              << std::setw(12) << r.run.summary.iterations << std::setw(10)
              << (r.run.summary.iterations == 0
                      ? std::string("-")
                      : Fixed(1e3 * r.run.summary.median_iteration_s, 1))
              << std::setw(12) << Fixed(s.rmse_t, 4) << std::setw(12)
              << Fixed(s.rmse_r, 5) << std::setw(12)
              << Fixed(r.run.test->online.rmse_t, 4) << "  ";
    const json sigmas = SigmasJson(r.run.summary.learned);
    for (const char* type : {"odom3", "gps3"}) {
      if (!sigmas.contains(type)) continue;
      for (double s : sigmas[type]) std::cout << Fixed(s, 4) << " ";
      if (std::string(type) == "odom3") std::cout << "| ";
    }
    std::cout << "\n";
  }
  // The acceptance figures (issue 26): fd and ift against the oracle and
  // the mle, test rmse_t.
  const auto rmse = [&](const std::string& model) {
    for (const Row& r : rows) {
      if (r.model == model) return r.run.test->smoothed.rmse_t;
    }
    return 0.0;
  };
  const auto change = [&](const std::string& model, const std::string& base) {
    const double percent = 100.0 * (rmse(model) / rmse(base) - 1.0);
    return (percent >= 0 ? "+" : "") + Fixed(percent, 2) + " %";
  };
  std::cout << "fd, ift test rmse_t against the oracle's: "
            << change("fd", "oracle") << ", " << change("ift", "oracle")
            << "; against the mle's: " << change("fd", "mle") << ", "
            << change("ift", "mle") << "\n";
}

json RowJson(const Row& r) {
  const TrajectoryErrors& s = r.run.test->smoothed;
  const TrajectoryErrors& o = r.run.test->online;
  return {{"model", r.model},
          {"sigmas", SigmasJson(r.run.summary.learned)},
          {"iterations", r.run.summary.iterations},
          {"test",
           {{"rmse_t", s.rmse_t},
            {"rmse_r", s.rmse_r},
            {"online_rmse_t", o.rmse_t},
            {"online_rmse_r", o.rmse_r}}},
          {"time_per_iteration_s", r.run.summary.median_iteration_s}};
}

}  // namespace

int RunReproduceNav3d(const Nav3dReproduceFlags& flags) {
  const std::filesystem::path out = flags.out;
  std::filesystem::create_directories(out);
  ThreadPool pool(ReproduceThreads(flags.threads));
  const std::vector<Recipe> recipes = Recipes();
  const std::vector<std::string> presets = {"d1", "mis"};
  std::ostringstream csv;
  csv << "preset,model,iterations,time_per_iteration_s,test_rmse_t,"
         "test_rmse_r,test_online_rmse_t,test_online_rmse_r\n";
  ProgressBar bar(static_cast<int>(presets.size() * recipes.size()),
                  !flags.json, "reproduce --nav3d");
  json presets_json = json::array();
  std::vector<std::vector<Row>> tables;
  int done = 0;
  for (std::size_t p = 0; p < presets.size(); ++p) {
    const std::string name = "nav3d-" + presets[p];
    const Dataset train = Generate(presets[p], flags.train_trajectories,
                                   flags.train_steps, flags.seed + 2 * p);
    const Dataset test = Generate(presets[p], flags.test_trajectories,
                                  flags.test_steps, flags.seed + 2 * p + 1);
    std::vector<Row> rows;
    json rows_json = json::array();
    for (const Recipe& recipe : recipes) {
      const std::string what = name + " " + recipe.name;
      bar.Update(done, what);
      TrainerOptions options;
      options.method = recipe.method;
      options.optimizer = recipe.optimizer;
      options.iterations = flags.iterations;
      options.anchor_weight = recipe.anchor_weight;
      options.gradient.polish_iterations = kReproducePolish;
      auto progress = [&](const IterationRecord& r) {
        bar.SetStatus(what + " iteration " + std::to_string(r.iteration + 1) +
                      "/" + std::to_string(options.iterations));
        return true;
      };
      Row row{
          recipe.name,
          RunLearning(options, train, &test, pool,
                      StartingModel(train, std::nullopt, nullptr), progress)};
      const TrajectoryErrors& s = row.run.test->smoothed;
      const TrajectoryErrors& o = row.run.test->online;
      csv << name << "," << row.model << "," << row.run.summary.iterations
          << "," << row.run.summary.median_iteration_s << "," << s.rmse_t << ","
          << s.rmse_r << "," << o.rmse_t << "," << o.rmse_r << "\n";
      rows_json.push_back(RowJson(row));
      rows.push_back(std::move(row));
      bar.Update(++done, what + " done");
    }
    presets_json.push_back({{"preset", name}, {"rows", rows_json}});
    tables.push_back(std::move(rows));
  }
  bar.Finish();
  WriteText(out / "nav3d.csv", csv.str());
  if (flags.json) {
    std::cout << json{{"presets", presets_json}}.dump() << "\n";
    return 0;
  }
  for (std::size_t p = 0; p < presets.size(); ++p) {
    PrintTable("nav3d-" + presets[p], flags,
               Nav3dOptions::Preset(presets[p]).misspecification, tables[p]);
  }
  std::cout << "\nWrote " << (out / "nav3d.csv").string() << "\n";
  return 0;
}

}  // namespace sigmad::cli
