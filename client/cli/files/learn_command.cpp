#include "cli/files/learn_command.h"

#include <iomanip>
#include <iostream>
#include <memory>
#include <sstream>
#include <thread>

#include "cli/daemon/learn_online.h"
#include "cli/files/learn_ranks.h"
#include "cli/files/learning_run.h"
#include "cli/files/parse_vector.h"
#include "cli/output/help_text.h"
#include "cli/output/json_output.h"
#include "cli/output/model_text.h"
#include "cli/output/progress_bar.h"
#include "sigmad/error.h"
#include "sigmad/proto/dataset_json.h"
#include "sigmad/proto/model_json.h"

namespace sigmad::cli {
namespace {

struct LearnFlags {
  std::string train;
  std::string test;
  std::string method = "fd";
  std::string optimizer = "lm";
  double learning_rate = 0.05;
  int iterations = 100;
  double lambda = 0.0;
  double mle_prior = 10.0;
  double rotation_weight = 1.0;
  std::string loss = "smoothed";
  int threads = 0;
  std::string init;
  std::string init_model;
  int polish = 0;
  std::vector<std::string> learn;
  std::string out;
  bool json = false;
  OnlineLearnFlags online;
};

TrainerOptions OptionsFromFlags(const LearnFlags& flags) {
  TrainerOptions options;
  options.method = *ParseLearnMethod(flags.method);
  options.optimizer = *ParseOptimizer(flags.optimizer);
  options.learning_rate = flags.learning_rate;
  options.iterations = flags.iterations;
  options.lambda = flags.lambda;
  options.anchor_weight = flags.mle_prior;
  options.residual_weights = Eigen::Vector3d(1, 1, flags.rotation_weight);
  options.loss =
      flags.loss == "online" ? LossMode::kOnline : LossMode::kSmoothed;
  options.learn = flags.learn;
  options.gradient.polish_iterations = flags.polish;
  return options;
}

// The model training starts from: --init-model, then --init's sigmas.
ObservationModel StartFromFlags(const LearnFlags& flags, const Dataset& train) {
  std::optional<Eigen::VectorXd> initial;
  if (!flags.init.empty()) {
    initial = ParseVector(
        flags.init, ModelParameters::ForTrajectories(train.trajectories).size(),
        "--init");
  }
  std::optional<ObservationModel> init_model;
  if (flags.init_model == "data") {
    init_model = train.generating_model;
  } else if (!flags.init_model.empty()) {
    init_model = ReadModelFile(flags.init_model).sigmas;
  }
  return StartingModel(train, initial, init_model ? &*init_model : nullptr);
}

// Whether training starts from every sigma 1, the default.
bool StartsFromOnes(const LearnFlags& flags) {
  return flags.init.empty() && flags.init_model.empty();
}

// On stderr, when the default start drops what the dataset's model has (a
// bias, a kernel: the Plaza files' model).
void WarnOfTheDefaultStart(const LearnFlags& flags, const Dataset& train) {
  const std::string beyond = BeyondSigmas(train.generating_model);
  if (!StartsFromOnes(flags) || beyond.empty()) return;
  std::cerr << "sigmactl: warning: learning starts from every sigma 1, "
               "without the "
            << beyond << " of " << flags.train
            << "'s model: --init-model data starts from that model\n";
}

// Rank 0 alone prints: the other ranks' std::cout goes nowhere meanwhile.
class QuietUnless {
 public:
  explicit QuietUnless(bool speak)
      : saved_(speak ? nullptr : std::cout.rdbuf(nullptr)) {}
  ~QuietUnless() {
    if (saved_ != nullptr) {
      std::cout.rdbuf(saved_);
      std::cout.clear();
    }
  }
  QuietUnless(const QuietUnless&) = delete;
  QuietUnless& operator=(const QuietUnless&) = delete;

 private:
  std::streambuf* saved_;
};

void PrintLearnJson(const LearnFlags& flags, const LearningRun& run,
                    const ObservationModel& start, const Dataset& train,
                    const std::optional<Dataset>& test,
                    const RankContext& ranks) {
  const TrainerSummary& s = run.summary;
  nlohmann::json out = {
      {"method", flags.method},
      {"optimizer", flags.optimizer},
      {"iterations", s.iterations},
      {"termination", s.termination},
      {"time_per_iteration_s", s.median_iteration_s},
      {"total_s", s.total_s},
      {"start", ObservationModelToJson(start)},
      {"model", ObservationModelToJson(s.learned)},
      {"model_rescaled", ObservationModelToJson(s.rescaled)},
      {"scale", s.scale},
      {"generating_model", ObservationModelToJson(train.generating_model)},
      {"train", ErrorsToJson(run.train.smoothed,
                             GroundTruthHeadingsKnown(train.trajectories))}};
  if (run.test) {
    out["test"] = ErrorsToJson(run.test->smoothed,
                               GroundTruthHeadingsKnown(test->trajectories));
  }
  if (ranks.ranks > 1) {
    const ExchangeStats stats = ranks.stats();
    out["mpi"] = {{"ranks", ranks.ranks},
                  {"gathers", stats.gathers},
                  {"wait_s", stats.wait_s},
                  {"exchange_s", stats.exchange_s}};
  }
  std::cout << out.dump() << "\n";
}

void PrintLearnHuman(const LearnFlags& flags, const LearnMethod method,
                     const LearningRun& run, const ObservationModel& start,
                     const Dataset& train, const std::optional<Dataset>& test,
                     const RankContext& ranks) {
  const TrainerSummary& s = run.summary;
  std::cout << std::setprecision(4);
  std::cout << "method        " << flags.method
            << (method == LearnMethod::kMle || method == LearnMethod::kOracle
                    ? std::string()
                    : " (" +
                          std::string(method == LearnMethod::kLeo
                                          ? "adam, LEO's settings"
                                          : flags.optimizer) +
                          ")")
            << ", " << s.iterations << " iterations, " << s.termination << ", "
            << s.median_iteration_s * 1e3 << " ms per iteration\n"
            << "start         " << SigmasText(start)
            << (StartsFromOnes(flags) ? "  (every sigma 1: no --init or "
                                        "--init-model)"
                                      : "")
            << "\n"
            << "learned       " << SigmasText(s.learned) << "\n"
            << "rescaled      " << SigmasText(s.rescaled) << "  (x " << s.scale
            << ", maximum-likelihood scale)\n";
  if (train.generating_model.Has(FactorType::kOdom) ||
      train.generating_model.Has(FactorType::kGps)) {
    std::cout << "generating    " << SigmasText(train.generating_model) << "\n";
  }
  // rmse_r only where the ground truth has a heading to compare with.
  const auto errors = [](const TrajectoryErrors& e, bool heading) {
    std::ostringstream out;
    out << std::setprecision(4) << "rmse_t " << e.rmse_t << " m, rmse_t_axis "
        << e.rmse_t_axis << " m";
    if (heading) out << ", rmse_r " << e.rmse_r << " rad";
    return out.str();
  };
  const bool heading = GroundTruthHeadingsKnown(train.trajectories);
  std::cout << "train         " << errors(run.train.smoothed, heading) << "\n";
  if (run.test) {
    std::cout << "test          "
              << errors(run.test->smoothed,
                        GroundTruthHeadingsKnown(test->trajectories))
              << " (" << run.test->trajectories << " trajectories)\n";
  }
  if (!heading) {
    std::cout << "(the ground truth has no heading: poses are judged on x, y "
                 "only)\n";
  }
  if (ranks.ranks > 1) {
    const ExchangeStats stats = ranks.stats();
    std::cout << "mpi           " << ranks.ranks << " ranks, " << stats.gathers
              << " gathers: " << stats.wait_s
              << " s waiting for the slowest rank, " << stats.exchange_s
              << " s exchanging\n";
  }
  if (!flags.out.empty()) std::cout << "wrote         " << flags.out << "\n";
}

// One process's part of `learn --train`: all of it, or one rank's.
int LearnOnRank(const LearnFlags& flags, const RankContext& ranks) {
  const bool writer = ranks.rank == 0;
  const QuietUnless quiet(writer);
  const TrainerOptions options = OptionsFromFlags(flags);
  const Dataset train = ReadDatasetFile(flags.train);
  std::optional<Dataset> test;
  if (!flags.test.empty()) test = ReadDatasetFile(flags.test);
  const ObservationModel start = StartFromFlags(flags, train);
  if (writer) WarnOfTheDefaultStart(flags, train);
  const ModelParameters parameters =
      ModelParameters::ForLearning(options.learn, train.trajectories, start);
  const int threads = flags.threads > 0 ? flags.threads : DefaultThreads();
  ThreadPool pool(threads);

  ProgressBar bar(flags.iterations, !flags.json && writer,
                  "learn " + flags.method);
  auto progress = [&](const IterationRecord& r) {
    if (flags.json) {
      std::cout << IterationToJson(r, parameters).dump() << "\n" << std::flush;
    } else {
      std::ostringstream status;
      status << std::setprecision(4) << "loss " << r.loss << "  rmse_t "
             << r.train.rmse_t << "  rmse_r " << r.train.rmse_r;
      bar.Update(r.iteration + 1, status.str());
    }
    return true;
  };
  const LearningRun run = RunLearning(options, train, test ? &*test : nullptr,
                                      pool, start, progress, &ranks.exchange);
  bar.Finish();
  const TrainerSummary& s = run.summary;
  if (!flags.out.empty() && writer) {
    WriteModelFile({flags.method, s.learned, s.rescaled, s.scale}, flags.out);
  }
  if (flags.json) {
    PrintLearnJson(flags, run, start, train, test, ranks);
  } else {
    PrintLearnHuman(flags, options.method, run, start, train, test, ranks);
  }
  return 0;
}

int RunLearn(const LearnFlags& flags) {
  return RunOnRanks(
      [&flags](const RankContext& ranks) { return LearnOnRank(flags, ranks); });
}

// How to learn: method, optimizer and the loss's weights.
void AddMethodFlags(CLI::App* cmd, LearnFlags& flags) {
  cmd->add_option("--method", flags.method,
                  "fd (the paper's finite differences), fd-central, ift "
                  "(implicit function theorem), leo, mle, oracle")
      ->capture_default_str()
      ->check(
          CLI::IsMember({"fd", "fd-central", "ift", "leo", "mle", "oracle"}));
  cmd->add_option("--optimizer", flags.optimizer,
                  "lm (Levenberg-Marquardt), gd (gradient descent, the "
                  "paper's), adam")
      ->capture_default_str()
      ->check(CLI::IsMember({"lm", "gd", "adam"}));
  cmd->add_option("--lr", flags.learning_rate,
                  "Step size of gd and adam (on log sigma)")
      ->capture_default_str();
  cmd->add_option("--iterations", flags.iterations, "Iteration limit")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--lambda", flags.lambda, "Weight of lambda*|theta|^2")
      ->capture_default_str();
  cmd->add_option("--mle-prior", flags.mle_prior,
                  "Weight k of k*|log sigma - log sigma_mle|^2 (0 = the "
                  "paper's plain tracking loss)")
      ->capture_default_str();
  cmd->add_option("--rotation-weight", flags.rotation_weight,
                  "Weight of heading residuals in the tracking loss")
      ->capture_default_str();
  cmd->add_option("--loss", flags.loss,
                  "smoothed (after the last update) or online (each pose "
                  "after its own update)")
      ->capture_default_str()
      ->check(CLI::IsMember({"smoothed", "online"}));
}

// On the daemon (--train-tag / --train-sessions without --train), or here.
int RunChosen(const LearnFlags& flags) {
  if (flags.train.empty()) {
    return RunLearnOnline(
        flags.online, {flags.method, flags.optimizer, flags.iterations,
                       flags.learning_rate, flags.mle_prior, flags.init,
                       flags.out, flags.json, flags.learn, flags.init_model});
  }
  return RunLearn(flags);
}

}  // namespace

void AddLearnCommand(CLI::App& app, std::function<int()>& run) {
  auto flags = std::make_shared<LearnFlags>();
  CLI::App* cmd = app.add_subcommand(
      "learn",
      "Learn sigmas with the smoother in the loop, here or on sigmad.\n"
      "Embedded (--train FILE): learns here, then reports accuracy on the\n"
      "training and test sets. Online (--train-tag / --train-sessions with\n"
      "--addr or SIGMAD_ADDR): starts a job on the daemon's sessions; with\n"
      "--follow a progress bar, then the job's result.\n"
      "On MPI (mpirun -np N / srun sigmactl learn --train FILE ...): the\n"
      "ranks share the training and test trajectories, balanced by pose\n"
      "count; each replays its share on its own --threads (default: the\n"
      "cores over the ranks on the machine) and every iteration gathers\n"
      "every trajectory's results on every rank, summed in trajectory\n"
      "order: model, history and accuracy are bit-identical to one\n"
      "process for any N. Every rank reads the whole file. Rank 0 alone\n"
      "prints and writes --out; an error on any rank ends every rank with\n"
      "that rank's message and a non-zero exit. Without mpirun/srun MPI is\n"
      "not initialized.");
  AddExamples(cmd,
              {"sigmactl learn --train train.json --test test.json --method "
               "fd --out model.json",
               "sigmactl learn --train train.json --method ift --optimizer "
               "adam --iterations 200 --json",
               "sigmactl learn --train-tag train --test-tag test --method ift "
               "--follow --addr 127.0.0.1:7474",
               "mpirun -np 4 sigmactl learn --train train.json --method fd "
               "--threads 2 --out model.json"});
  cmd->add_option("--train", flags->train, "Training dataset (ground truth)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--test", flags->test, "Test dataset")
      ->check(CLI::ExistingFile);
  AddMethodFlags(cmd, *flags);
  cmd->add_option("--threads", flags->threads,
                  "Worker threads (default: all cores; under MPI, per rank: "
                  "the cores over the ranks on this machine)");
  cmd->add_option("--init", flags->init,
                  "Initial sigmas, comma separated (default all 1), in the "
                  "order odom x,y,theta then gps x,y,theta");
  cmd->add_option("--polish", flags->polish,
                  "Full relinearizations of the smoother after each replay "
                  "in training, so that its estimate is the optimum ift "
                  "assumes (test accuracy uses the plain smoother)")
      ->capture_default_str()
      ->check(CLI::Range(0, 100));
  cmd->add_option("--init-model", flags->init_model,
                  "Start from a model file's model, which also gives the "
                  "biases, scales and kernels to keep or learn; 'data': the "
                  "training set's own (--train: the file's generating model; "
                  "online: the model the training sessions were created "
                  "with). Without it or --init every sigma starts at 1, "
                  "which learn prints as its start and warns of when the "
                  "data's model has more (a bias, a kernel)");
  cmd->add_option("--learn", flags->learn,
                  "What to learn, comma separated: odom.sigma, range.sigma, "
                  "range.bias, odom.scale, range.huber (a kernel's c), "
                  "odom.x, ..., and feature weights: odom.x@dist, "
                  "gps.sigma@hdop, range.bias@range, ... [default: every "
                  "sigma, plus each bias and scale the initial model "
                  "declares and its feature weights]")
      ->delimiter(',');
  cmd->add_option("--out,-o", flags->out, "Write the learned model (JSON)");
  cmd->add_flag("--json", flags->json,
                "One JSON line per iteration, then a summary line (online "
                "--follow: the job's progress, then the job)");
  AddOnlineLearnFlags(cmd, flags->online);
  cmd->callback([flags, &run] {
    if (flags->train.empty() && !OnlineLearnRequested(flags->online)) {
      throw CLI::RequiredError("--train");
    }
    run = [flags] { return RunChosen(*flags); };
  });
}

}  // namespace sigmad::cli
