#include "cli/files/generate_command.h"

#include <algorithm>
#include <initializer_list>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "cli/files/parse_vector.h"
#include "cli/output/help_text.h"
#include "cli/output/progress_bar.h"
#include "sigmad/data/city.h"
#include "sigmad/data/nav2d.h"
#include "sigmad/data/nav3d.h"
#include "sigmad/error.h"
#include "sigmad/proto/dataset_json.h"

namespace sigmad::cli {
namespace {

constexpr const char* kCityPreset = "city";
// Poses per trajectory when --steps is not given (city: CityOptions'
// default).
constexpr int kNav2dDefaultSteps = 100;

struct GenerateFlags {
  std::string preset = "d1";
  int trajectories = 1;
  int steps = kNav2dDefaultSteps;
  bool steps_given = false;
  std::uint64_t seed = 0;
  std::string odom_sigmas;
  std::string gps_sigmas;
  // nav2d misspecification (Nav2dOptions' fields of the same names; 0 = off).
  double gps_correlation = 0.0;
  double odom_scale_bias = 0.0;
  double odom_heading_drift = 0.0;
  double gps_outlier_dof = 0.0;
  std::string loop_sigmas;
  int blocks = CityOptions().blocks;
  bool blocks_given = false;
  std::string out;
  bool json = false;
};

// nav3d's presets under the prefix "nav3d-" (nav3d-d1, nav3d-mis).
constexpr std::string_view kNav3dPrefix = "nav3d-";

std::vector<std::string> PresetNames() {
  std::vector<std::string> names = Nav2dOptions::PresetNames();
  names.emplace_back(kCityPreset);
  for (const std::string& name : Nav3dOptions::PresetNames()) {
    names.push_back(std::string(kNav3dPrefix) + name);
  }
  return names;
}

std::string KnownPresets() {
  std::string known;
  for (const std::string& name : PresetNames()) {
    known += known.empty() ? "" : ", ";
    known += name;
  }
  return known;
}

Dataset GenerateCityDataset(const GenerateFlags& flags) {
  if (!flags.gps_sigmas.empty()) {
    throw InvalidArgumentError(
        "--gps-sigmas does not apply to --preset city: city datasets have "
        "odometry and loop closures, no gps (use --odom-sigmas and "
        "--loop-sigmas)");
  }
  CityOptions options;
  options.trajectories = flags.trajectories;
  if (flags.steps_given) options.steps = flags.steps;
  options.seed = flags.seed;
  options.blocks = flags.blocks;
  if (!flags.odom_sigmas.empty()) {
    options.odom_sigmas = ParseVector(flags.odom_sigmas, 3, "--odom-sigmas");
  }
  if (!flags.loop_sigmas.empty()) {
    options.loop_sigmas = ParseVector(flags.loop_sigmas, 3, "--loop-sigmas");
  }
  return GenerateCity(options);
}

// Throws InvalidArgumentError "<flag><why>" for the first flag given.
void RefuseFlags(
    std::initializer_list<std::pair<bool, const char*>> flags_given,
    const std::string& why) {
  for (const auto& [given, flag] : flags_given) {
    if (given) throw InvalidArgumentError(std::string(flag) + why);
  }
}

Dataset GenerateNav2dDataset(const GenerateFlags& flags) {
  RefuseFlags({{!flags.loop_sigmas.empty(), "--loop-sigmas"},
               {flags.blocks_given, "--blocks"}},
              " applies only to --preset city; the nav2d preset " +
                  flags.preset + " has no loop closures and no streets");
  Nav2dOptions options = Nav2dOptions::Preset(flags.preset);
  options.trajectories = flags.trajectories;
  options.steps = flags.steps_given ? flags.steps : kNav2dDefaultSteps;
  options.seed = flags.seed;
  if (!flags.odom_sigmas.empty()) {
    options.odom_sigmas = ParseVector(flags.odom_sigmas, 3, "--odom-sigmas");
  }
  if (!flags.gps_sigmas.empty()) {
    options.gps_sigmas = ParseVector(flags.gps_sigmas, 3, "--gps-sigmas");
  }
  options.gps_correlation = flags.gps_correlation;
  options.odom_scale_bias = flags.odom_scale_bias;
  options.odom_heading_drift = flags.odom_heading_drift;
  options.gps_outlier_dof = flags.gps_outlier_dof;
  return GenerateNav2d(options);
}

// nav3d: its sigmas are six (x, y, z, rx, ry, rz) and its
// misspecification the preset's; the nav2d and city flags do not apply.
Dataset GenerateNav3dDataset(const GenerateFlags& flags) {
  RefuseFlags({{!flags.loop_sigmas.empty(), "--loop-sigmas"},
               {flags.blocks_given, "--blocks"},
               {flags.gps_correlation != 0.0, "--gps-correlation"},
               {flags.odom_scale_bias != 0.0, "--odom-scale-bias"},
               {flags.odom_heading_drift != 0.0, "--odom-heading-drift"},
               {flags.gps_outlier_dof != 0.0, "--gps-outlier-dof"}},
              " does not apply to --preset " + flags.preset +
                  " (nav3d-mis is the misspecified nav3d preset)");
  Nav3dOptions options =
      Nav3dOptions::Preset(flags.preset.substr(kNav3dPrefix.size()));
  options.trajectories = flags.trajectories;
  options.steps = flags.steps_given ? flags.steps : kNav2dDefaultSteps;
  options.seed = flags.seed;
  if (!flags.odom_sigmas.empty()) {
    options.odom_sigmas = ParseVector(flags.odom_sigmas, 6, "--odom-sigmas");
  }
  if (!flags.gps_sigmas.empty()) {
    options.gps_sigmas = ParseVector(flags.gps_sigmas, 6, "--gps-sigmas");
  }
  return GenerateNav3d(options);
}

int RunGenerate(const GenerateFlags& flags) {
  const std::vector<std::string> names = PresetNames();
  if (std::find(names.begin(), names.end(), flags.preset) == names.end()) {
    throw InvalidArgumentError("unknown preset '" + flags.preset +
                               "'; known presets: " + KnownPresets());
  }
  const bool city = flags.preset == kCityPreset;
  // The generators report no progress: a spinner for big sets.
  ProgressBar bar(0, !flags.json, "generate " + flags.preset);
  const bool nav3d = flags.preset.starts_with(kNav3dPrefix);
  const Dataset dataset = city    ? GenerateCityDataset(flags)
                          : nav3d ? GenerateNav3dDataset(flags)
                                  : GenerateNav2dDataset(flags);
  bar.SetStatus("writing " + flags.out);
  WriteDatasetFile(dataset, flags.out);
  bar.Finish();

  const std::size_t trajectories = dataset.trajectories.size();
  const std::size_t steps =
      trajectories > 0 ? dataset.trajectories[0].num_steps() : 0;
  std::size_t factors = 0;
  std::size_t loops = 0;
  for (const Trajectory& t : dataset.trajectories) {
    factors += t.num_factors();
    for (const Factor& f : t.factors()) {
      loops += f.type == FactorType::kBetween;
    }
  }
  if (flags.json) {
    nlohmann::json out = {
        {"file", flags.out},    {"preset", dataset.preset},
        {"seed", dataset.seed}, {"trajectories", trajectories},
        {"steps", steps},       {"factors", factors}};
    if (city) {
      out["blocks"] = flags.blocks;
      out["loop_closures"] = loops;
    }
    std::cout << out.dump() << "\n";
  } else {
    std::cout << "wrote " << trajectories << " trajectories x " << steps
              << " steps (" << factors << " factors";
    if (city) std::cout << ", " << loops << " loop closures";
    std::cout << ", preset " << dataset.preset << ", seed " << dataset.seed
              << ") to " << flags.out << "\n";
  }
  return 0;
}

}  // namespace

namespace {

// Misspecified nav2d data: noise the Gaussian model does not describe.
void AddMisspecificationFlags(CLI::App* cmd, GenerateFlags& flags) {
  cmd->add_option("--gps-correlation", flags.gps_correlation,
                  "GPS noise AR(1) in time with coefficient R in [0, 1), "
                  "std still the gps sigma (d1, d2) [default: 0]")
      ->type_name("R");
  cmd->add_option("--odom-scale-bias", flags.odom_scale_bias,
                  "Odometry translation scaled by (1 + B) before the noise, "
                  "|B| < 0.5 (d1, d2) [default: 0]")
      ->type_name("B");
  cmd->add_option("--odom-heading-drift", flags.odom_heading_drift,
                  "D rad added to every odometry heading change before the "
                  "noise (d1, d2) [default: 0]")
      ->type_name("D");
  cmd->add_option("--gps-outlier-dof", flags.gps_outlier_dof,
                  "Heavy-tailed gps noise: Student-t with NU > 2 degrees of "
                  "freedom, std the gps sigma; 0 = Gaussian (d1, d2) "
                  "[default: 0]")
      ->type_name("NU");
}

}  // namespace

void AddGenerateCommand(CLI::App& app, std::function<int()>& run) {
  auto flags = std::make_shared<GenerateFlags>();
  CLI::App* cmd = app.add_subcommand(
      "generate",
      "Generate trajectories with ground truth into a dataset file.\n"
      "Presets:\n"
      "  d1    nav2d, odometry + gps, odom sigmas 0.1,0.1,0.1, gps 1,1,0.1\n"
      "  d2    nav2d, odometry + gps, odom sigmas 1,2,0.1, gps 2,1,0.1\n"
      "  city  Manhattan-world pose graph (like M3500): 1 m steps on a grid\n"
      "        of streets, a prior on pose 0, odometry, and loop closures\n"
      "        (between) on half the revisits; odom and loop sigmas\n"
      "        0.05,0.05,0.01\n"
      "  nav3d-d1   a drone's 6-dof flight (SE(3) poses, \"space\": \"se3\"):\n"
      "        odom3 every step, gps3 every fifth pose; odom sigmas\n"
      "        0.05,0.05,0.05,0.01,0.01,0.02, gps 1,1,1.5,0.05,0.05,0.1\n"
      "  nav3d-mis  nav3d-d1 misspecified: odometry scale bias 0.1, yaw\n"
      "        drift 0.02 rad a step, gps AR(1) 0.9 and Student-t 3");
  AddExamples(cmd,
              {"sigmactl generate --preset d1 --trajectories 5 --steps 100 "
               "--seed 1 --out train.json",
               "sigmactl generate --preset nav3d-d1 -n 5 --out drone.json",
               "sigmactl generate --preset d1 --gps-correlation 0.9 "
               "--gps-outlier-dof 4 --odom-scale-bias 0.05 --out "
               "misspecified.json",
               "sigmactl generate --preset city --steps 3000 --blocks 20 "
               "--out city.json"});
  cmd->add_option("--preset", flags->preset,
                  "Generator and generating sigmas: d1, d2, city, nav3d-d1 or "
                  "nav3d-mis")
      ->capture_default_str();
  cmd->add_option("--trajectories,-n", flags->trajectories,
                  "Number of trajectories")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  CLI::Option* steps =
      cmd->add_option("--steps,-t", flags->steps,
                      "Poses per trajectory [default: 100, city 1000]")
          ->check(CLI::PositiveNumber);
  cmd->add_option("--seed", flags->seed, "Random seed (same seed, same data)")
      ->capture_default_str();
  cmd->add_option("--odom-sigmas", flags->odom_sigmas,
                  "Override the preset's odometry sigmas: x,y,theta "
                  "(nav3d: x,y,z,rx,ry,rz)");
  cmd->add_option("--gps-sigmas", flags->gps_sigmas,
                  "Override the preset's gps sigmas: x,y,theta (d1, d2; "
                  "nav3d: x,y,z,rx,ry,rz)");
  AddMisspecificationFlags(cmd, *flags);
  cmd->add_option("--loop-sigmas", flags->loop_sigmas,
                  "Override the loop-closure sigmas: x,y,theta (city)");
  CLI::Option* blocks =
      cmd->add_option("--blocks", flags->blocks,
                      "The city is N x N blocks of 10 m (city)")
          ->capture_default_str()
          ->check(CLI::Range(1, 100000));
  cmd->add_option("--out,-o", flags->out, "Dataset file to write (JSON)")
      ->required();
  cmd->add_flag("--json", flags->json,
                "Print one JSON object: file, preset, seed, trajectories, "
                "steps, factors");
  cmd->callback([flags, steps, blocks, &run] {
    flags->steps_given = steps->count() > 0;
    flags->blocks_given = blocks->count() > 0;
    run = [flags] { return RunGenerate(*flags); };
  });
}

}  // namespace sigmad::cli
