#include "cli/plot/plot_command.h"

#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>

#include "cli/files/model_option.h"
#include "cli/output/help_text.h"
#include "cli/output/progress_bar.h"
#include "cli/plot/svg_plot.h"
#include "sigmad/error.h"
#include "sigmad/proto/dataset_json.h"
#include "sigmad/proto/model_json.h"
#include "sigmad/solve/trajectory_replay.h"

namespace sigmad::cli {
namespace {

struct PlotFlags {
  // trajectory
  std::string data;
  int trajectory = 0;
  std::string model = "true";
  // history
  std::vector<std::string> histories;
  std::string out;
  bool json = false;
};

// What a plot wrote: one JSON object with --json, a line for people else.
void Report(const PlotFlags& flags, const std::string& kind,
            const std::vector<Series>& series, nlohmann::json details) {
  if (!flags.json) {
    std::cout << "wrote " << flags.out << "\n";
    return;
  }
  nlohmann::json names = nlohmann::json::array();
  for (const Series& s : series) names.push_back(s.label);
  details["file"] = flags.out;
  details["kind"] = kind;
  details["series"] = names;
  std::cout << details.dump() << "\n";
}

void Write(const std::string& path, const std::string& svg) {
  std::ofstream out(path);
  if (!out) throw IoError("cannot write " + path);
  out << svg;
  if (!out) throw IoError("cannot write " + path);
}

int RunTrajectoryPlot(const PlotFlags& flags) {
  const Dataset dataset = ReadDatasetFile(flags.data);
  if (flags.trajectory < 0 ||
      flags.trajectory >= static_cast<int>(dataset.trajectories.size())) {
    throw InvalidArgumentError(
        "--trajectory " + std::to_string(flags.trajectory) + ": the file has " +
        std::to_string(dataset.trajectories.size()) + " trajectories");
  }
  const Trajectory& t = dataset.trajectories[flags.trajectory];
  const ObservationModel model = flags.model == "true"
                                     ? dataset.generating_model
                                     : ReadModelFile(flags.model).sigmas;
  ProgressBar bar(0, !flags.json, "plot trajectory");
  bar.SetStatus(std::to_string(t.num_steps()) + " poses");
  Isam2 smoother;
  ReplayResult replay;
  ReplayTrajectory(t, &model, &smoother, &replay);

  LineChart chart;
  chart.title = t.name + " (" + flags.data + ")";
  chart.x_label = "x (m)";
  chart.y_label = "y (m)";
  chart.equal_aspect = true;
  Series gps{"gps", {}, {}, "#999999", true, 1.0};
  for (const Factor& f : t.factors()) {
    if (f.type == FactorType::kGps) {
      gps.x.push_back(f.z.x());
      gps.y.push_back(f.z.y());
    } else if (f.type == FactorType::kGpsXy) {
      gps.x.push_back(f.z_xy.x());
      gps.y.push_back(f.z_xy.y());
    }
  }
  auto path = [](std::string label, const std::vector<SE2>& poses,
                 double width) {
    Series s{std::move(label), {}, {}, "", false, width};
    for (const SE2& p : poses) {
      s.x.push_back(p.x());
      s.y.push_back(p.y());
    }
    return s;
  };
  if (!gps.x.empty()) chart.series.push_back(gps);
  if (t.has_ground_truth()) {
    chart.series.push_back(path("ground truth", t.ground_truth, 2.5));
  }
  chart.series.push_back(path("online", replay.online, 1.0));
  chart.series.push_back(path("smoothed", replay.smoothed, 1.5));
  Write(flags.out, RenderSvg(chart, 720, 560));
  bar.Finish();
  Report(flags, "trajectory", chart.series,
         {{"data", flags.data},
          {"trajectory", flags.trajectory},
          {"name", t.name},
          {"poses", t.num_steps()},
          {"model", flags.model}});
  return 0;
}

// A history CSV of `sigmactl reproduce`: iteration, elapsed_s, loss,
// train_rmse_t, train_rmse_r, ...
struct History {
  std::string label;
  std::vector<double> iteration, elapsed, loss, rmse_t, rmse_r;
};

History ReadHistory(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw IoError("cannot open " + path);
  History h;
  h.label = std::filesystem::path(path).stem().string();
  std::string line;
  std::getline(in, line);
  if (line.rfind("iteration,elapsed_s,loss,train_rmse_t,train_rmse_r", 0) !=
      0) {
    throw ParseError(path, 1,
                     "not a training history (expected the header of "
                     "`sigmactl reproduce`'s history_*.csv)");
  }
  int number = 1;
  while (std::getline(in, line)) {
    ++number;
    if (line.empty()) continue;
    std::stringstream row(line);
    std::string cell;
    std::vector<double> v;
    while (std::getline(row, cell, ',')) {
      try {
        v.push_back(std::stod(cell));
      } catch (const std::exception&) {
        throw ParseError(path, number, "'" + cell + "' is not a number");
      }
    }
    if (v.size() < 5) throw ParseError(path, number, "expected 5+ columns");
    h.iteration.push_back(v[0]);
    h.elapsed.push_back(v[1]);
    h.loss.push_back(v[2]);
    h.rmse_t.push_back(v[3]);
    h.rmse_r.push_back(v[4]);
  }
  return h;
}

int RunHistoryPlot(const PlotFlags& flags) {
  LineChart loss{
      "training loss", "training time (s)", "loss", {}, true, true, false};
  LineChart rmse_t{"training RMSE translation",
                   "iteration",
                   "RMSE_t (m)",
                   {},
                   false,
                   false,
                   false};
  LineChart rmse_r{"training RMSE rotation",
                   "iteration",
                   "RMSE_r (rad)",
                   {},
                   false,
                   false,
                   false};
  for (const std::string& file : flags.histories) {
    const History h = ReadHistory(file);
    loss.series.push_back({h.label, h.elapsed, h.loss, "", false, 1.5});
    rmse_t.series.push_back({h.label, h.iteration, h.rmse_t, "", false, 1.5});
    rmse_r.series.push_back({h.label, h.iteration, h.rmse_r, "", false, 1.5});
  }
  Write(flags.out, RenderSvgRow({loss, rmse_t, rmse_r}, 420, 380));
  Report(flags, "history", loss.series, {{"histories", flags.histories}});
  return 0;
}

}  // namespace

void AddPlotCommand(CLI::App& app, std::function<int()>& run) {
  auto flags = std::make_shared<PlotFlags>();
  CLI::App* cmd = app.add_subcommand(
      "plot", "Render SVG figures from dataset, model and history files.");
  cmd->require_subcommand(1);
  AddExamples(cmd, {"sigmactl plot trajectory --data test.json --model "
                    "model.json --out run.svg",
                    "sigmactl plot history results/history_d1_*.csv --out "
                    "d1.svg"});
  CLI::App* trajectory = cmd->add_subcommand(
      "trajectory",
      "A trajectory and its online and smoothed estimates under a model.\n"
      "Ground truth, gps, and the smoother's estimates: each pose right\n"
      "after its own update, and all of them after the last.");
  AddExamples(trajectory,
              {"sigmactl plot trajectory --data test.json --model model.json "
               "--out run.svg",
               "sigmactl plot trajectory --data test.json --trajectory 3 "
               "--out true.svg --json"});
  trajectory->add_option("--data", flags->data, "Dataset file")
      ->required()
      ->check(CLI::ExistingFile);
  trajectory
      ->add_option("--trajectory", flags->trajectory,
                   "Index of the trajectory in the file")
      ->capture_default_str();
  AddModelOption(trajectory, flags->model,
                 "'true' (generating sigmas) or a model file")
      ->capture_default_str();
  trajectory->add_option("--out,-o", flags->out, "SVG file to write")
      ->required();
  trajectory->add_flag("--json", flags->json,
                       "Print one JSON object: file, data, trajectory, "
                       "poses, series");
  trajectory->callback(
      [flags, &run] { run = [flags] { return RunTrajectoryPlot(*flags); }; });
  CLI::App* history = cmd->add_subcommand(
      "history",
      "Convergence of training runs from reproduce's history files.\n"
      "Loss against time and RMSE against iteration, from the\n"
      "history_*.csv files `sigmactl reproduce` writes.");
  AddExamples(history, {"sigmactl plot history results/history_d1_*.csv "
                        "--out d1.svg"});
  history->add_option("files", flags->histories, "History CSV files")
      ->required()
      ->check(CLI::ExistingFile);
  history->add_option("--out,-o", flags->out, "SVG file to write")->required();
  history->add_flag("--json", flags->json,
                    "Print one JSON object: file, histories, series");
  history->callback(
      [flags, &run] { run = [flags] { return RunHistoryPlot(*flags); }; });
}

}  // namespace sigmad::cli
