// sigmad's flags on a CLI11 app, one step per concern, bound to a
// DaemonOptions whose values are their defaults. The order of the steps is
// the order of --help.
#pragma once

#include <CLI/CLI.hpp>

#include "daemon_options.h"

namespace sigmad::server {

// `options` must outlive the parse.
void AddDaemonFlags(CLI::App& app, DaemonOptions& options);

}  // namespace sigmad::server
