// Comma-separated numbers on the command line ("0.1,0.1,0.05").
#pragma once

#include <Eigen/Core>
#include <string>

namespace sigmad::cli {

// Throws InvalidArgumentError naming `what` unless `text` holds exactly
// `size` finite numbers separated by commas.
Eigen::VectorXd ParseVector(const std::string& text, int size,
                            const std::string& what);

}  // namespace sigmad::cli
