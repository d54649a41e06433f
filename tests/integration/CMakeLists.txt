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
