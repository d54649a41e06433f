#include "cli/output/help_text.h"

#include <sstream>

namespace sigmad::cli {
namespace {

// Command names are short: their summaries start at this column.
constexpr std::size_t kSubcommandColumn = 14;

}  // namespace

std::string HelpFormatter::make_subcommand(const CLI::App* sub) const {
  const std::string& description = sub->get_description();
  std::stringstream out;
  CLI::detail::format_help(out, sub->get_display_name(true),
                           description.substr(0, description.find('\n')),
                           kSubcommandColumn);
  return out.str();
}

std::string HelpFormatter::make_positionals(const CLI::App* app) const {
  const std::vector<const CLI::Option*> only_positional =
      app->get_options([](const CLI::Option* opt) {
        return !opt->get_group().empty() && opt->get_positional() &&
               !opt->nonpositional();
      });
  if (only_positional.empty()) return {};
  return make_group(get_label("Positionals"), true, only_positional);
}

void AddExamples(CLI::App* cmd, const std::vector<std::string>& examples) {
  std::string footer = examples.size() == 1 ? "Example:\n" : "Examples:\n";
  for (const std::string& example : examples) {
    footer += "  " + example + "\n";
  }
  footer.pop_back();
  cmd->footer(footer);
}

}  // namespace sigmad::cli
