// sigmactl's help layout: one-line summaries in the command list, examples
// after the options, an argument given positionally or by name listed once.
#include "cli/output/help_text.h"

#include <gtest/gtest.h>

#include <memory>
#include <string>

namespace sigmad::cli {
namespace {

TEST(HelpTextTest, CommandListShowsOnlyTheFirstLine) {
  CLI::App app("top", "tool");
  app.formatter(std::make_shared<HelpFormatter>());
  CLI::App* sub = app.add_subcommand(
      "thing", "Does the thing.\nAt length, on a second line.");
  AddExamples(sub, {"tool thing --fast", "tool thing --slow"});
  const std::string top = app.help();
  EXPECT_NE(top.find("Does the thing."), std::string::npos) << top;
  EXPECT_EQ(top.find("second line"), std::string::npos) << top;
  EXPECT_EQ(top.find("tool thing --fast"), std::string::npos) << top;

  const std::string own = sub->help();
  EXPECT_NE(own.find("At length, on a second line."), std::string::npos);
  const std::size_t examples = own.find(
      "Examples:\n  tool thing --fast\n"
      "  tool thing --slow");
  ASSERT_NE(examples, std::string::npos) << own;
  EXPECT_GT(examples, own.find("Options:"));
}

TEST(HelpTextTest, OneExampleIsSingular) {
  CLI::App app("top", "tool");
  AddExamples(&app, {"tool --version"});
  EXPECT_EQ(app.get_footer(), "Example:\n  tool --version");
}

TEST(HelpTextTest, PositionalOrNamedArgumentIsListedOnce) {
  CLI::App app("top", "tool");
  app.formatter(std::make_shared<HelpFormatter>());
  std::string file, other;
  app.add_option("file,--data", file, "The input");
  app.add_option("extra", other, "Only positional");
  const std::string help = app.help();
  EXPECT_NE(help.find("--data"), std::string::npos) << help;
  EXPECT_EQ(help.find("The input"), help.rfind("The input")) << help;
  EXPECT_NE(help.find("Positionals:"), std::string::npos) << help;
  EXPECT_NE(help.find("Only positional"), std::string::npos) << help;
  // Both forms parse.
  const char* positional[] = {"tool", "a.json"};
  app.parse(2, positional);
  EXPECT_EQ(file, "a.json");
}

}  // namespace
}  // namespace sigmad::cli
