#include "cli/generate_command.h"

#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>

#include "cli/parse_vector.h"
#include "sigmad/data/nav2d.h"
#include "sigmad/proto/dataset_json.h"

namespace sigmad::cli {
namespace {

struct GenerateFlags {
  std::string preset = "d1";
  int trajectories = 1;
  int steps = 100;
  std::uint64_t seed = 0;
  std::string odom_sigmas;
  std::string gps_sigmas;
  std::string out;
  bool json = false;
};

int RunGenerate(const GenerateFlags& flags) {
  Nav2dOptions options = Nav2dOptions::Preset(flags.preset);
  options.trajectories = flags.trajectories;
  options.steps = flags.steps;
  options.seed = flags.seed;
  if (!flags.odom_sigmas.empty()) {
    options.odom_sigmas = ParseVector(flags.odom_sigmas, 3, "--odom-sigmas");
  }
  if (!flags.gps_sigmas.empty()) {
    options.gps_sigmas = ParseVector(flags.gps_sigmas, 3, "--gps-sigmas");
  }
  const Dataset dataset = GenerateNav2d(options);
  WriteDatasetFile(dataset, flags.out);

  std::size_t factors = 0;
  for (const Trajectory& t : dataset.trajectories) factors += t.num_factors();
  if (flags.json) {
    nlohmann::json out = {
        {"file", flags.out},      {"preset", options.preset},
        {"seed", options.seed},   {"trajectories", options.trajectories},
        {"steps", options.steps}, {"factors", factors}};
    std::cout << out.dump() << "\n";
  } else {
    std::cout << "wrote " << options.trajectories << " trajectories x "
              << options.steps << " steps (" << factors << " factors, preset "
              << options.preset << ", seed " << options.seed << ") to "
              << flags.out << "\n";
  }
  return 0;
}

}  // namespace

void AddGenerateCommand(CLI::App& app, std::function<int()>& run) {
  auto flags = std::make_shared<GenerateFlags>();
  CLI::App* cmd = app.add_subcommand(
      "generate",
      "Generate nav2d trajectories (odometry + gps) into a dataset file.\n"
      "Example: sigmactl generate --preset d1 --trajectories 5 --steps 100 "
      "--seed 1 --out train.json");
  cmd->add_option("--preset", flags->preset,
                  "Generating sigmas: d1 (odom 0.1,0.1,0.1; gps 1,1,0.1) or "
                  "d2 (odom 1,2,0.1; gps 2,1,0.1)")
      ->capture_default_str();
  cmd->add_option("--trajectories,-n", flags->trajectories,
                  "Number of trajectories")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_option("--steps,-t", flags->steps, "Poses per trajectory")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_option("--seed", flags->seed, "Random seed (same seed, same data)")
      ->capture_default_str();
  cmd->add_option("--odom-sigmas", flags->odom_sigmas,
                  "Override the preset's odometry sigmas: x,y,theta");
  cmd->add_option("--gps-sigmas", flags->gps_sigmas,
                  "Override the preset's gps sigmas: x,y,theta");
  cmd->add_option("--out,-o", flags->out, "Dataset file to write (JSON)")
      ->required();
  cmd->add_flag("--json", flags->json, "Print a JSON summary");
  cmd->callback(
      [flags, &run] { run = [flags] { return RunGenerate(*flags); }; });
}

}  // namespace sigmad::cli
