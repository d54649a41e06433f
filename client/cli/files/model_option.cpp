#include "cli/files/model_option.h"

namespace sigmad::cli {

CLI::Option* AddModelOption(CLI::App* cmd, std::string& file,
                            const std::string& description) {
  return cmd->add_option("--model,--model-file", file, description);
}

}  // namespace sigmad::cli
