#include "cli/solve_command.h"

#include <fstream>
#include <iomanip>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>

#include "sigmad/data/pose_graph_io.h"
#include "sigmad/data/trajectory_metrics.h"
#include "sigmad/error.h"
#include "sigmad/proto/dataset_json.h"
#include "sigmad/solve/batch_solver.h"

namespace sigmad::cli {
namespace {

struct SolveFlags {
  std::string file;
  bool batch = false;
  std::string method = "lm";
  int max_iterations = 100;
  bool json = false;
};

// Sigma of the prior that anchors a pose graph without absolute factors.
// The minimum is gauge-invariant, so the anchored pose keeps its value and
// the prior adds nothing to the final error.
constexpr double kAnchorSigma = 1e-4;

struct SolveReport {
  std::string kind;  // "dataset" or "pose_graph"
  std::size_t poses = 0;
  std::size_t factors = 0;
  int trajectories = 0;
  BatchSolverSummary batch;  // summed over trajectories (iterations: max)
  bool has_accuracy = false;
  TrajectoryErrors accuracy;
  std::vector<std::string> notes;
};

// Dataset files are JSON objects; anything else is a pose-graph text file.
bool LooksLikeJson(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw IoError("cannot open " + path);
  char c = 0;
  while (in.get(c) && std::isspace(static_cast<unsigned char>(c))) {
  }
  return c == '{';
}

void Accumulate(const BatchSolverSummary& s, BatchSolverSummary* total) {
  total->iterations = std::max(total->iterations, s.iterations);
  total->linear_solves += s.linear_solves;
  total->initial_error += s.initial_error;
  total->final_error += s.final_error;
  total->solve_s += s.solve_s;
  if (!s.converged() || total->linear_solves == s.linear_solves) {
    total->termination = s.termination;
  }
}

SolveReport SolveDataset(const std::string& path,
                         const BatchSolverOptions& options) {
  const Dataset dataset = ReadDatasetFile(path);
  SolveReport report;
  report.kind = "dataset";
  report.trajectories = static_cast<int>(dataset.trajectories.size());
  TrajectoryErrorsMean mean;
  for (const Trajectory& t : dataset.trajectories) {
    const FactorGraph graph = t.Graph();
    Values values = t.AbsoluteGuess();
    Accumulate(SolveBatch(graph, &values, options), &report.batch);
    report.poses += values.size();
    report.factors += graph.size();
    if (t.has_ground_truth()) {
      mean.Add(CompareTrajectories(values.poses(), t.ground_truth));
    }
  }
  report.has_accuracy = mean.count() > 0;
  report.accuracy = mean.Mean();
  return report;
}

bool HasAbsoluteFactor(const FactorGraph& graph) {
  for (const Factor& f : graph) {
    if (f.arity() == 1) return true;
  }
  return false;
}

SolveReport SolvePoseGraph(const std::string& path,
                           const BatchSolverOptions& options) {
  PoseGraph pg = ReadPoseGraph(path);
  SolveReport report;
  report.kind = "pose_graph";
  report.notes = pg.warnings;
  if (pg.initial.empty()) throw InvalidArgumentError(path + " has no poses");
  if (!HasAbsoluteFactor(pg.graph)) {
    const Key first = pg.initial.keys().front();
    pg.graph.Add(Factor::Prior(first, pg.initial.At(first),
                               DiagonalNoise::Isotropic(3, kAnchorSigma)));
    report.notes.push_back("anchored pose " + std::to_string(first) +
                           " with a prior (the graph has no absolute factor)");
  }
  report.batch = SolveBatch(pg.graph, &pg.initial, options);
  report.poses = pg.initial.size();
  report.factors = pg.graph.size();
  report.trajectories = 1;
  return report;
}

void Print(const SolveFlags& flags, const SolveReport& r) {
  const BatchSolverSummary& b = r.batch;
  if (flags.json) {
    nlohmann::json out = {{"file", flags.file},
                          {"kind", r.kind},
                          {"solver", "batch"},
                          {"method", flags.method},
                          {"trajectories", r.trajectories},
                          {"poses", r.poses},
                          {"factors", r.factors},
                          {"iterations", b.iterations},
                          {"linear_solves", b.linear_solves},
                          {"initial_error", b.initial_error},
                          {"final_error", b.final_error},
                          {"solve_s", b.solve_s},
                          {"termination", TerminationName(b.termination)},
                          {"notes", r.notes}};
    if (r.has_accuracy) {
      out["rmse_t"] = r.accuracy.rmse_t;
      out["rmse_t_axis"] = r.accuracy.rmse_t_axis;
      out["rmse_r"] = r.accuracy.rmse_r;
    }
    std::cout << out.dump() << "\n";
    return;
  }
  std::cout << std::setprecision(10);
  std::cout << "file          " << flags.file << " (" << r.kind << ", "
            << r.trajectories << " trajectories)\n"
            << "size          " << r.poses << " poses, " << r.factors
            << " factors\n"
            << "solver        batch "
            << (flags.method == "gn" ? "Gauss-Newton" : "Levenberg-Marquardt")
            << "\n"
            << "iterations    " << b.iterations << " (" << b.linear_solves
            << " linear solves), " << TerminationName(b.termination) << "\n"
            << "error         " << b.initial_error << " -> " << b.final_error
            << "  (0.5 sum |e|^2_Sigma)\n"
            << std::setprecision(4) << "solve time    " << b.solve_s << " s\n";
  if (r.has_accuracy) {
    std::cout << "accuracy      rmse_t " << r.accuracy.rmse_t
              << " m, rmse_t_axis " << r.accuracy.rmse_t_axis << " m, rmse_r "
              << r.accuracy.rmse_r << " rad (mean over trajectories)\n";
  }
  for (const std::string& note : r.notes)
    std::cout << "note          " << note << "\n";
}

int RunSolve(const SolveFlags& flags) {
  BatchSolverOptions options;
  options.method = flags.method == "gn"
                       ? BatchSolverOptions::Method::kGaussNewton
                       : BatchSolverOptions::Method::kLevenbergMarquardt;
  options.max_iterations = flags.max_iterations;
  const SolveReport report = LooksLikeJson(flags.file)
                                 ? SolveDataset(flags.file, options)
                                 : SolvePoseGraph(flags.file, options);
  Print(flags, report);
  return 0;
}

}  // namespace

void AddSolveCommand(CLI::App& app, std::function<int()>& run) {
  auto flags = std::make_shared<SolveFlags>();
  CLI::App* cmd = app.add_subcommand(
      "solve",
      "Optimize a dataset file (each trajectory from its gps) or a pose-graph\n"
      "file (g2o or TORO, from its vertices) and report error and accuracy.\n"
      "Example: sigmactl solve train.json --batch --json");
  cmd->add_option("file", flags->file, "Dataset (.json) or pose-graph file")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_flag("--batch", flags->batch,
                "Batch nonlinear least squares over the whole graph (default)");
  cmd->add_option("--method", flags->method,
                  "Batch method: lm (Levenberg-Marquardt) or gn "
                  "(Gauss-Newton)")
      ->capture_default_str()
      ->check(CLI::IsMember({"lm", "gn"}));
  cmd->add_option("--max-iterations", flags->max_iterations, "Iteration limit")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  cmd->add_flag("--json", flags->json, "Print one JSON object");
  cmd->callback([flags, &run] { run = [flags] { return RunSolve(*flags); }; });
}

}  // namespace sigmad::cli
