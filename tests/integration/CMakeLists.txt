# Tests that run the real binaries.
add_executable(sigmactl_embedded_test sigmactl_embedded_test.cpp)
target_link_libraries(sigmactl_embedded_test PRIVATE GTest::gtest_main
                      nlohmann_json::nlohmann_json sigmad_warnings)
target_compile_definitions(sigmactl_embedded_test PRIVATE
                           SIGMACTL_PATH="$<TARGET_FILE:sigmactl>")
add_dependencies(sigmactl_embedded_test sigmactl)
gtest_discover_tests(sigmactl_embedded_test
  PROPERTIES ENVIRONMENT "SIGMAD_DATA_DIR=${SIGMAD_DATA_DIR}"
  DISCOVERY_TIMEOUT 60)

# sigmactl import mrclam on Dataset 6, read back with the dataset reader.
add_executable(sigmactl_mrclam_test sigmactl_mrclam_test.cpp)
target_link_libraries(sigmactl_mrclam_test PRIVATE GTest::gtest_main
                      sigmad::core sigmad::proto nlohmann_json::nlohmann_json
                      sigmad_warnings)
target_compile_definitions(sigmactl_mrclam_test PRIVATE
                           SIGMACTL_PATH="$<TARGET_FILE:sigmactl>")
add_dependencies(sigmactl_mrclam_test sigmactl)
gtest_discover_tests(sigmactl_mrclam_test
  PROPERTIES ENVIRONMENT "SIGMAD_DATA_DIR=${SIGMAD_DATA_DIR}"
  DISCOVERY_TIMEOUT 60)

add_executable(sigmad_server_test sigmad_server_test.cpp)
target_link_libraries(sigmad_server_test PRIVATE GTest::gtest_main sigmad::core
                      sigmad::proto nlohmann_json::nlohmann_json
                      sigmad_warnings)
target_compile_definitions(sigmad_server_test PRIVATE
                           SIGMAD_PATH="$<TARGET_FILE:sigmad>")
add_dependencies(sigmad_server_test sigmad)
gtest_discover_tests(sigmad_server_test DISCOVERY_TIMEOUT 60
                     PROPERTIES TIMEOUT 300)

# An se3 session over a socket, through a SIGKILL and a restart.
add_executable(sigmad_se3_test sigmad_se3_test.cpp)
target_link_libraries(sigmad_se3_test PRIVATE GTest::gtest_main sigmad::core
                      nlohmann_json::nlohmann_json sigmad_warnings)
target_compile_definitions(sigmad_se3_test PRIVATE
                           SIGMAD_PATH="$<TARGET_FILE:sigmad>")
add_dependencies(sigmad_se3_test sigmad)
gtest_discover_tests(sigmad_se3_test DISCOVERY_TIMEOUT 60
                     PROPERTIES TIMEOUT 300)

# Slowloris, missing hello, idle peers, floods, bad input, deaf peers and
# requests during shutdown against the real daemon.
add_executable(sigmad_hostile_input_test sigmad_hostile_input_test.cpp)
target_link_libraries(sigmad_hostile_input_test PRIVATE GTest::gtest_main
                      sigmad::core nlohmann_json::nlohmann_json
                      sigmad_warnings)
target_compile_definitions(sigmad_hostile_input_test PRIVATE
                           SIGMAD_PATH="$<TARGET_FILE:sigmad>")
add_dependencies(sigmad_hostile_input_test sigmad)
gtest_discover_tests(sigmad_hostile_input_test DISCOVERY_TIMEOUT 60
                     PROPERTIES TIMEOUT 300)

# kill -9 / restart cycles while streaming (SIGMAD_CRASH_CYCLES, default 3).
add_executable(sigmad_crash_test sigmad_crash_test.cpp)
target_link_libraries(sigmad_crash_test PRIVATE GTest::gtest_main
                      sigmad::core nlohmann_json::nlohmann_json
                      sigmad_warnings)
target_compile_definitions(sigmad_crash_test PRIVATE
                           SIGMAD_PATH="$<TARGET_FILE:sigmad>")
add_dependencies(sigmad_crash_test sigmad)
gtest_discover_tests(sigmad_crash_test DISCOVERY_TIMEOUT 60
                     PROPERTIES TIMEOUT 600)

# Tests of sigmactl against real daemons (when sigmad is built): NAME.cpp.
function(sigmactl_daemon_test name)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE sigmad_cli GTest::gtest_main
                        nlohmann_json::nlohmann_json sigmad_warnings)
  target_compile_definitions(${name} PRIVATE
                             SIGMACTL_PATH="$<TARGET_FILE:sigmactl>"
                             SIGMAD_PATH="$<TARGET_FILE:sigmad>"
                             SIGMAD_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  add_dependencies(${name} sigmactl sigmad)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60
                       PROPERTIES TIMEOUT 300
                       ENVIRONMENT "SIGMAD_DATA_DIR=${SIGMAD_DATA_DIR}")
endfunction()

if(TARGET sigmad)
  # sigmactl's online commands against the real daemon.
  sigmactl_daemon_test(sigmactl_online_test)
  # Three daemons given as one address list: placement by tag, qualified
  # ids, a learning job on its sessions' replica.
  sigmactl_daemon_test(sigmactl_replicas_test)
  # The data directory on a 3 MB tmpfs: fill, refusal (ping fails), free,
  # writes taken again, restart.
  sigmactl_daemon_test(sigmad_disk_full_test)
  # TLS: the protocol through the client library and sigmactl, mutual TLS,
  # the refusals (wrong CA, plain client, no handshake, no client cert).
  sigmactl_daemon_test(sigmad_tls_test)
endif()

# Feature models over the wire: carried features, weights and formulas,
# the errors for what factors do not carry, learning a weight.
add_executable(sigmad_features_test sigmad_features_test.cpp)
target_link_libraries(sigmad_features_test PRIVATE GTest::gtest_main
                      sigmad::core sigmad::proto nlohmann_json::nlohmann_json
                      sigmad_warnings)
target_compile_definitions(sigmad_features_test PRIVATE
                           SIGMAD_PATH="$<TARGET_FILE:sigmad>")
add_dependencies(sigmad_features_test sigmad)
gtest_discover_tests(sigmad_features_test DISCOVERY_TIMEOUT 60
                     PROPERTIES TIMEOUT 300)

# sigmactl learn under mpirun: bit-identical to one process for 1-3 ranks;
# skips when built without MPI.
add_executable(sigmactl_mpi_test sigmactl_mpi_test.cpp)
target_link_libraries(sigmactl_mpi_test PRIVATE GTest::gtest_main
                      nlohmann_json::nlohmann_json sigmad_warnings)
target_compile_definitions(sigmactl_mpi_test PRIVATE
                           SIGMACTL_PATH="$<TARGET_FILE:sigmactl>"
                           SIGMAD_SOURCE_DATA_DIR="${CMAKE_SOURCE_DIR}/data")
if(SIGMAD_WITH_MPI)
  target_compile_definitions(sigmactl_mpi_test PRIVATE
                             SIGMAD_MPIEXEC="${MPIEXEC_EXECUTABLE}")
endif()
add_dependencies(sigmactl_mpi_test sigmactl)
gtest_discover_tests(sigmactl_mpi_test DISCOVERY_TIMEOUT 60
                     PROPERTIES TIMEOUT 300
                     ENVIRONMENT "SIGMAD_DATA_DIR=${SIGMAD_DATA_DIR}")
