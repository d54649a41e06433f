#include "cli/reproduce/reproduce_plaza.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "cli/files/learning_run.h"
#include "cli/output/progress_bar.h"
#include "cli/plot/svg_plot.h"
#include "cli/reproduce/reproduce_rows.h"
#include "sigmad/data/plaza.h"
#include "sigmad/error.h"
#include "sigmad/learn/mle.h"
#include "sigmad/proto/model_json.h"

namespace sigmad::cli {
namespace {

using nlohmann::json;
using Row = ReproduceRow;

// The model learning starts from: GTSAM's example odometry sigmas, no
// scale error, range σ 2 m with no bias under Huber c = 3 (whitened).
ObservationModel InitialModel() {
  ObservationModel m;
  m.Set(FactorType::kOdom, DiagonalNoise(Eigen::Vector3d(0.05, 0.01, 0.1)));
  m.SetScale(FactorType::kOdom, 1.0);
  m.Set(FactorType::kRange, DiagonalNoise::Isotropic(1, 2.0));
  m.SetBias(FactorType::kRange, 0.0);
  m.SetRobust(FactorType::kRange, RobustKernel::Make(RobustKind::kHuber, 3.0));
  return m;
}

const std::vector<std::string> kLearn = {
    "odom.sigma", "odom.scale", "range.sigma", "range.bias", "range.huber"};

// The feature model (DESIGN.md §4a): odometry noise per second, σ(z) =
// σ₁ · dt^0.5 · exp(w · turn) (a random walk in time: the exponent of dt is
// held, so a model learned at 5 Hz serves 10 Hz); range noise and bias as
// functions of range and of the beacon (one-hot, beacon 0 the reference).
const std::vector<std::string> kFeatureLearn = {
    "odom.sigma",           "odom.sigma@turn",      "odom.scale",
    "range.sigma",          "range.sigma@range",    "range.sigma@beacon:1",
    "range.sigma@beacon:5", "range.sigma@beacon:6", "range.bias",
    "range.bias@range",     "range.bias@beacon:1",  "range.bias@beacon:5",
    "range.bias@beacon:6",  "range.huber"};

// InitialModel() per second: σ₁ = σ_step / √dt at Plaza1's rate, and the
// held term 0.5 · log_dt on every odometry sigma.
ObservationModel FeatureInitialModel(double dt) {
  ObservationModel m = InitialModel();
  m.Set(FactorType::kOdom,
        DiagonalNoise(m.Get(FactorType::kOdom).SigmasVector() / std::sqrt(dt)));
  for (int d = 0; d < 3; ++d) {
    m.SetFeatureWeight(FactorType::kOdom, Quantity::kSigma, d,
                       Feature::Parse("log_dt"), 0.5);
  }
  return m;
}

// The median time between poses.
double MedianStep(const PlazaRun& run) {
  std::vector<double> dt;
  for (std::size_t i = 1; i < run.ground_truth.size(); ++i) {
    dt.push_back(run.ground_truth[i].t - run.ground_truth[i - 1].t);
  }
  std::nth_element(dt.begin(), dt.begin() + dt.size() / 2, dt.end());
  return dt[dt.size() / 2];
}

// A model learned at one pose rate used at another: odometry noise is a
// random walk in time, so its per-step sigmas scale with √(Δt'/Δt); range
// noise is per measurement and stays.
ObservationModel AtRate(ObservationModel model, double from_dt, double to_dt) {
  if (model.Has(FactorType::kOdom)) {
    const Eigen::VectorXd s = model.Get(FactorType::kOdom).SigmasVector();
    model.Set(FactorType::kOdom, DiagonalNoise(s * std::sqrt(to_dt / from_dt)));
  }
  return model;
}

struct TestSets {
  std::vector<Trajectory> plaza1_test, plaza2, plaza1_whole, plaza2_whole;
  double dt1 = 0.2, dt2 = 0.1;
};

json Accuracy(const std::vector<Trajectory>& runs, const ObservationModel& m,
              ThreadPool& pool) {
  const ModelEvaluation e = EvaluateModel(runs, m, Isam2Options{}, pool);
  // RMSE_xy: the Euclidean translation RMSE (no heading truth here).
  return {{"rmse_xy", e.smoothed.rmse_t}, {"online_rmse_xy", e.online.rmse_t}};
}

void Evaluate(Row& row, const TestSets& sets, bool dead_reckoning,
              bool per_step, ThreadPool& pool) {
  // Plaza2 runs at twice Plaza1's rate: the odometry sigmas move with it,
  // unless the row is a fixed per-step setting (GTSAM's example).
  const ObservationModel at2 =
      per_step ? row.learned : AtRate(row.learned, sets.dt1, sets.dt2);
  const auto eval = [&](const std::vector<Trajectory>& runs,
                        const ObservationModel& m) {
    return dead_reckoning
               ? Accuracy(WithoutFactors(runs, FactorType::kRange), m, pool)
               : Accuracy(runs, m, pool);
  };
  row.results["plaza1_test"] = eval(sets.plaza1_test, row.learned);
  row.results["plaza2"] = eval(sets.plaza2, at2);
  row.results["plaza1_whole"] = eval(sets.plaza1_whole, row.learned);
  row.results["plaza2_whole"] = eval(sets.plaza2_whole, at2);
}

// A test window under the best learned model, its ground truth and dead
// reckoning, with the beacons.
std::string TrajectorySvg(const Trajectory& t, const ObservationModel& model,
                          const Beacons& beacons, const std::string& title) {
  Isam2 smoother;
  ReplayResult learned, dead;
  ReplayTrajectory(t, &model, &smoother, &learned);
  const std::vector<Trajectory> odometry =
      WithoutFactors({t}, FactorType::kRange);
  ReplayTrajectory(odometry[0], &model, &smoother, &dead);
  LineChart chart;
  chart.title = title;
  chart.x_label = "x (m)";
  chart.y_label = "y (m)";
  chart.equal_aspect = true;
  chart.series.push_back(
      PoseSeries("ground truth (RTK)", t.ground_truth, "#222"));
  chart.series.push_back(PoseSeries("dead reckoning", dead.smoothed, "#aaa"));
  chart.series.push_back(
      PoseSeries("learned (fd), smoothed", learned.smoothed, "#1f77b4"));
  chart.series.push_back(
      PoseSeries("learned (fd), online", learned.online, "#ff7f0e"));
  Series b{"beacons", {}, {}, "#d62728", true, 4.0};
  for (const auto& [id, p] : beacons) {
    b.x.push_back(p.x());
    b.y.push_back(p.y());
  }
  chart.series.push_back(b);
  return RenderSvg(chart, 720, 560);
}

void PrintTable(const std::vector<Row>& rows) {
  std::cout << std::fixed << std::setprecision(2)
            << "RMSE_xy (m), smoothed / online; the ground truth has no "
               "heading, so poses are judged on x, y\n"
            << std::left << std::setw(16) << "model" << std::setw(16)
            << "plaza1 test" << std::setw(16) << "plaza2" << std::setw(16)
            << "plaza1 whole" << std::setw(16) << "plaza2 whole"
            << "s/iteration\n";
  for (const Row& r : rows) {
    std::cout << std::setw(16) << r.model;
    for (const char* set :
         {"plaza1_test", "plaza2", "plaza1_whole", "plaza2_whole"}) {
      std::ostringstream cell;
      cell << std::fixed << std::setprecision(2)
           << r.results[set]["rmse_xy"].get<double>() << " / "
           << r.results[set]["online_rmse_xy"].get<double>();
      std::cout << std::setw(16) << cell.str();
    }
    if (r.iterations > 0) {
      std::cout << std::setprecision(3) << r.time_per_iteration_s
                << std::setprecision(2);
    }
    std::cout << "\n";
  }
}

}  // namespace

namespace {

// The experiment's data: training windows, test sets, pose rates.
struct PlazaData {
  Dataset plaza1;  // its windows; the first `n_train` train
  std::size_t n_train = 0;
  std::vector<Trajectory> train;
  TestSets sets;
};

PlazaData LoadPlaza(const PlazaReproduceFlags& flags) {
  const PlazaRun run1 = ReadPlazaRun(flags.data, "plaza1");
  const PlazaRun run2 = ReadPlazaRun(flags.data, "plaza2");
  PlazaOptions windows;
  windows.window = flags.window;
  PlazaOptions whole;
  whole.window = 0;
  PlazaData d;
  d.plaza1 = PlazaDataset(run1, windows);
  // The first 60 % of Plaza1's windows train.
  const std::vector<Trajectory>& all = d.plaza1.trajectories;
  d.n_train = std::max<std::size_t>(1, all.size() * 6 / 10);
  d.train.assign(all.begin(), all.begin() + d.n_train);
  d.sets.plaza1_test.assign(all.begin() + d.n_train, all.end());
  d.sets.plaza2 = PlazaDataset(run2, windows).trajectories;
  d.sets.plaza1_whole = PlazaDataset(run1, whole).trajectories;
  d.sets.plaza2_whole = PlazaDataset(run2, whole).trajectories;
  d.sets.dt1 = MedianStep(run1);
  d.sets.dt2 = MedianStep(run2);
  return d;
}

// Every row, in the order of the table, evaluated on every set.
std::vector<Row> ComputeRows(const PlazaData& d, int iterations, bool quiet,
                             ThreadPool& pool) {
  ProgressBar bar(9, !quiet, "reproduce plaza");
  std::vector<Row> rows;
  rows.emplace_back("dead-reckoning", PlazaOptions::DefaultModel());
  Evaluate(rows.back(), d.sets, true, true, pool);
  bar.Update(1, "gtsam-example");
  rows.emplace_back("gtsam-example", PlazaOptions::DefaultModel());
  Evaluate(rows.back(), d.sets, false, true, pool);
  // The paper's loss (no prior): 11 windows × 500 poses do not overfit 7
  // numbers.
  const RowRecipe plain{kLearn, InitialModel()};
  const RowRecipe features{kFeatureLearn, FeatureInitialModel(d.sets.dt1)};
  int done = 2;
  for (const auto& [name, recipe] :
       {std::pair{"mle", &plain}, std::pair{"mle-features", &features}}) {
    bar.Update(done++, name);
    rows.push_back(MleRow(name, *recipe, d.train));
    // The feature model is per second already.
    Evaluate(rows.back(), d.sets, false, recipe == &features, pool);
  }
  const std::tuple<const char*, LearnMethod, const RowRecipe*> learners[] = {
      {"fd", LearnMethod::kFd, &plain},
      {"ift", LearnMethod::kIft, &plain},
      {"leo", LearnMethod::kLeo, &plain},
      {"features-fd", LearnMethod::kFd, &features},
      {"features-ift", LearnMethod::kIft, &features}};
  for (const auto& [name, method, recipe] : learners) {
    bar.Update(done++, name);
    rows.push_back(
        LearnRow(name, method, iterations, *recipe, d.train, pool, bar));
    Evaluate(rows.back(), d.sets, false, recipe == &features, pool);
  }
  bar.Finish();
  for (Row& r : rows) {
    if (r.model == "dead-reckoning") continue;
    const bool feature_row = r.model.find("features") != std::string::npos;
    r.parameters =
        ParametersJson(r.learned, feature_row ? kFeatureLearn : kLearn);
  }
  return rows;
}

// plaza.csv and the rows as the --json form.
json WriteRows(const std::vector<Row>& rows, const std::filesystem::path& out) {
  std::ostringstream csv;
  csv << std::setprecision(6)
      << "model,set,rmse_xy,online_rmse_xy,time_per_iteration_s\n";
  json rows_json = json::array();
  for (const Row& r : rows) {
    for (const char* set :
         {"plaza1_test", "plaza2", "plaza1_whole", "plaza2_whole"}) {
      csv << r.model << "," << set << ","
          << r.results[set]["rmse_xy"].get<double>() << ","
          << r.results[set]["online_rmse_xy"].get<double>() << ","
          << r.time_per_iteration_s << "\n";
    }
    rows_json.push_back(RowJson(r));
  }
  WriteText(out / "plaza.csv", csv.str());
  return rows_json;
}

void PrintReport(const PlazaReproduceFlags& flags, const PlazaData& d,
                 const std::vector<Row>& rows,
                 const std::filesystem::path& out) {
  std::cout << "train: the first " << d.n_train << " of "
            << d.plaza1.trajectories.size() << " Plaza1 windows of "
            << flags.window << " poses; test: the other "
            << d.sets.plaza1_test.size() << ", all " << d.sets.plaza2.size()
            << " of Plaza2, and each whole run\n"
            << "ranges attached to the next pose; each window starts at the "
               "ground truth's position, heading of travel\n"
            << "Plaza2 (" << d.sets.dt2 << " s per pose) gets the learned "
            << "odometry sigmas x sqrt(" << d.sets.dt2 << "/" << d.sets.dt1
            << "), per-second rates\n\n";
  PrintTable(rows);
  std::cout << "\n";
  for (const Row& r : rows) {
    std::cout << std::left << std::setw(16) << r.model << r.parameters.dump()
              << (r.note.empty() ? "" : "  (" + r.note + ")") << "\n";
  }
  std::cout << "Wrote " << (out / "plaza.csv").string() << " and "
            << (out / "plaza_trajectory.svg").string() << "\n";
}

}  // namespace

int RunReproducePlaza(const PlazaReproduceFlags& flags) {
  const int threads = ReproduceThreads(flags.threads);
  ThreadPool pool(threads);
  const PlazaData d = LoadPlaza(flags);
  const std::vector<Row> rows =
      ComputeRows(d, flags.iterations, flags.json, pool);
  const std::filesystem::path out(flags.out);
  std::filesystem::create_directories(out);
  const json rows_json = WriteRows(rows, out);
  const Trajectory& window = d.sets.plaza1_test.front();
  WriteText(
      out / "plaza_trajectory.svg",
      TrajectorySvg(window,
                    std::find_if(rows.begin(), rows.end(),
                                 [](const Row& r) { return r.model == "fd"; })
                        ->learned,
                    d.plaza1.beacons,
                    window.name + " (held out): fd model, beacons in red"));
  if (!flags.json) {
    PrintReport(flags, d, rows, out);
    return 0;
  }
  std::cout << json{{"train",
                     {{"run", "plaza1"},
                      {"windows", d.n_train},
                      {"window", flags.window}}},
                    {"attach", "next"},
                    {"ground_truth_heading", false},
                    {"plaza2_odometry_sigmas",
                     "scaled by sqrt(dt2/dt1) = " +
                         std::to_string(std::sqrt(d.sets.dt2 / d.sets.dt1))},
                    {"rows", rows_json}}
                   .dump()
            << "\n";
  return 0;
}

}  // namespace sigmad::cli
