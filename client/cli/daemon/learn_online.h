// The online form of `sigmactl learn`: learn.start on daemon sessions
// (--train-tag / --train-sessions with --addr or SIGMAD_ADDR), and with
// --follow a progress bar from job.subscribe, then the job's result.
#pragma once

#include <CLI/CLI.hpp>
#include <string>
#include <vector>

#include "cli/daemon/tls_flags.h"

namespace sigmad::cli {

struct OnlineLearnFlags {
  std::string addr;
  double timeout_s = 30.0;
  TlsFlags tls;
  std::string train_tag;
  std::string train_sessions;
  std::string test_tag;
  std::string test_sessions;
  bool follow = false;
};

// The learning settings shared with the embedded form.
struct OnlineLearnSettings {
  std::string method;
  std::string optimizer;
  int iterations = 100;
  double learning_rate = 0.05;
  double mle_prior = 10.0;
  std::string init;  // "odom x,y,θ,gps x,y,θ", or empty for all ones
  std::string out;
  bool json = false;
  std::vector<std::string> learn;  // learn.start's "learn"; empty: default
  std::string init_model;  // a model file's sigmas as "init" (over `init`)
};

void AddOnlineLearnFlags(CLI::App* cmd, OnlineLearnFlags& flags);
// True if --train-tag or --train-sessions was given.
bool OnlineLearnRequested(const OnlineLearnFlags& flags);
int RunLearnOnline(const OnlineLearnFlags& flags,
                   const OnlineLearnSettings& settings);

}  // namespace sigmad::cli
