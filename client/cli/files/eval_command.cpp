#include "cli/files/eval_command.h"

#include <iomanip>
#include <iostream>
#include <memory>
#include <sstream>
#include <thread>

#include "cli/files/model_option.h"
#include "cli/output/help_text.h"
#include "cli/output/json_output.h"
#include "cli/output/progress_bar.h"
#include "sigmad/learn/tracking_loss.h"
#include "sigmad/proto/dataset_json.h"
#include "sigmad/proto/model_json.h"

namespace sigmad::cli {
namespace {

struct EvalFlags {
  std::string data;
  std::string model = "true";
  bool rescaled = false;
  int threads = 0;
  bool json = false;
};

int RunEval(const EvalFlags& flags) {
  const Dataset dataset = ReadDatasetFile(flags.data);
  ObservationModel model = dataset.generating_model;
  if (flags.model != "true") {
    const ModelFile file = ReadModelFile(flags.model);
    model = flags.rescaled ? file.rescaled : file.sigmas;
  }
  const int threads = flags.threads > 0
                          ? flags.threads
                          : std::max(1u, std::thread::hardware_concurrency());
  ThreadPool pool(threads);
  // EvaluateModel reports no progress: a spinner for big test sets.
  ProgressBar bar(0, !flags.json, "eval");
  bar.SetStatus(std::to_string(dataset.trajectories.size()) + " trajectories");
  const ModelEvaluation e =
      EvaluateModel(dataset.trajectories, model, Isam2Options(), pool);
  bar.Finish();
  const bool heading = GroundTruthHeadingsKnown(dataset.trajectories);
  if (flags.json) {
    nlohmann::json out = {{"data", flags.data},
                          {"model", ObservationModelToJson(model)},
                          {"trajectories", e.trajectories},
                          {"smoothed", ErrorsToJson(e.smoothed, heading)},
                          {"online", ErrorsToJson(e.online, heading)}};
    // The smoothed figures at top level, as `solve` prints them.
    out.update(ErrorsToJson(e.smoothed, heading));
    std::cout << out.dump() << "\n";
    return 0;
  }
  const auto line = [&](const TrajectoryErrors& r) {
    std::ostringstream out;
    out << std::setprecision(4) << "rmse_t " << r.rmse_t << " m, rmse_t_axis "
        << r.rmse_t_axis << " m";
    if (heading) out << ", rmse_r " << r.rmse_r << " rad";
    return out.str();
  };
  std::cout << std::setprecision(4) << "data          " << flags.data << " ("
            << e.trajectories << " trajectories)\n"
            << "model         " << flags.model << "\n"
            << "smoothed      " << line(e.smoothed) << "\n"
            << "online        " << line(e.online) << "\n";
  if (!heading) {
    std::cout << "(the ground truth has no heading: poses are judged on x, y "
                 "only)\n";
  }
  return 0;
}

}  // namespace

void AddEvalCommand(CLI::App& app, std::function<int()>& run) {
  auto flags = std::make_shared<EvalFlags>();
  CLI::App* cmd = app.add_subcommand(
      "eval",
      "Accuracy of a model: a dataset replayed through the smoother.\n"
      "Every trajectory through iSAM2 under the model, against ground\n"
      "truth: smoothed (after the last update) and online (each pose right\n"
      "after its own update).");
  AddExamples(cmd, {"sigmactl eval --data test.json --model model.json",
                    "sigmactl eval test.json --model true --json"});
  cmd->add_option("data,--data", flags->data,
                  "Dataset file with ground truth (or as the first argument)")
      ->required()
      ->check(CLI::ExistingFile);
  AddModelOption(cmd, flags->model,
                 "'true' (the file's generating sigmas) or a model file "
                 "written by `sigmactl learn --out`")
      ->capture_default_str();
  cmd->add_flag("--rescaled", flags->rescaled,
                "Use the model file's maximum-likelihood rescaled sigmas");
  cmd->add_option("--threads", flags->threads,
                  "Worker threads (default: all cores)");
  cmd->add_flag("--json", flags->json, "Print one JSON object");
  cmd->callback([flags, &run] { run = [flags] { return RunEval(*flags); }; });
}

}  // namespace sigmad::cli
