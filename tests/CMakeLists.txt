include(GoogleTest)

# sigmad_add_test(name source...): one GoogleTest binary, registered with
# CTest; tests find the shared data through SIGMAD_DATA_DIR.
function(sigmad_add_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE ${SIGMAD_TEST_LIBS} GTest::gtest_main
                        sigmad_warnings)
  gtest_discover_tests(${name}
    PROPERTIES ENVIRONMENT "SIGMAD_DATA_DIR=${SIGMAD_DATA_DIR}"
    DISCOVERY_TIMEOUT 60)
endfunction()

set(SIGMAD_DATA_DIR "${CMAKE_SOURCE_DIR}/../shared/data" CACHE PATH
    "Directory of the public pose graphs used by tests")

add_subdirectory(unit)
add_subdirectory(integration)

if(SIGMAD_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
