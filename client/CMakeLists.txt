# sigmactl: the command-line client. Embedded subcommands work on files
# without a daemon.
add_library(sigmad_cli STATIC
  cli/parse_vector.cpp
  cli/generate_command.cpp
  cli/solve_command.cpp
  cli/progress_bar.cpp
  cli/json_output.cpp
  cli/learning_run.cpp
  cli/learn_command.cpp
  cli/eval_command.cpp
  cli/svg_plot.cpp
  cli/reproduce_command.cpp
)
target_include_directories(sigmad_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(sigmad_cli
  PUBLIC sigmad::core sigmad::proto CLI11::CLI11
  PRIVATE sigmad_warnings)

add_executable(sigmactl cli/sigmactl_main.cpp)
target_link_libraries(sigmactl PRIVATE sigmad_cli sigmad_warnings)
