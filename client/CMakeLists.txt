# sigmactl: the command-line client. Embedded subcommands work on files
# without a daemon; online ones talk to sigmad through sigmad_client.
find_package(Boost 1.74 REQUIRED)
find_package(Threads REQUIRED)
# The client library: JSON-RPC over TCP (Asio in lib/client.cpp only).
add_library(sigmad_client STATIC
  lib/address.cpp
  lib/address_list.cpp
  lib/placement.cpp
  lib/client.cpp
  lib/wire.cpp
  lib/reply_scan.cpp
)
target_include_directories(sigmad_client PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(sigmad_client
  PUBLIC sigmad::core sigmad::proto nlohmann_json::nlohmann_json
  PRIVATE Boost::headers Threads::Threads sigmad_warnings)

add_library(sigmad_cli STATIC
  cli/parse_vector.cpp
  cli/generate_command.cpp
  cli/import_command.cpp
  cli/reproduce_plaza.cpp
  cli/feature_bound.cpp
  cli/reproduce_features.cpp
  cli/solve_command.cpp
  cli/progress_bar.cpp
  cli/terminal.cpp
  cli/help_text.cpp
  cli/json_output.cpp
  cli/learning_run.cpp
  cli/learn_command.cpp
  cli/eval_command.cpp
  cli/svg_plot.cpp
  cli/reproduce_command.cpp
  cli/plot_command.cpp
  cli/connection.cpp
  cli/replicas.cpp
  cli/replica_selection.cpp
  cli/model_text.cpp
  cli/online_commands.cpp
  cli/session_commands.cpp
  cli/stream_command.cpp
  cli/learn_online.cpp
  cli/load_report.cpp
  cli/load_worker.cpp
  cli/load_command.cpp
  cli/daemon_process.cpp
  cli/learn_ranks.cpp
)
target_include_directories(sigmad_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(sigmad_cli
  PUBLIC sigmad::core sigmad::proto sigmad_client CLI11::CLI11
  PRIVATE Threads::Threads sigmad_warnings)

# The MPI TrajectoryExchange (cli/mpi_exchange.cpp) with SIGMAD_WITH_MPI only.
if(SIGMAD_WITH_MPI)
  target_sources(sigmad_cli PRIVATE cli/mpi_exchange.cpp)
  target_compile_definitions(sigmad_cli PRIVATE SIGMAD_WITH_MPI=1)
  target_link_libraries(sigmad_cli PRIVATE MPI::MPI_CXX)
endif()

add_executable(sigmactl cli/sigmactl_main.cpp)
target_link_libraries(sigmactl PRIVATE sigmad_cli sigmad_warnings)

install(TARGETS sigmactl RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
