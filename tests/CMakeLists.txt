include(GoogleTest)

# sigmad_add_test(name source...): one GoogleTest binary, registered with
# CTest; tests find the repo's data/ through SIGMAD_DATA_DIR.
function(sigmad_add_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE ${SIGMAD_TEST_LIBS} GTest::gtest_main
                        sigmad_warnings)
  target_compile_definitions(${name} PRIVATE
    SIGMAD_SOURCE_DATA_DIR="${CMAKE_SOURCE_DIR}/data")
  gtest_discover_tests(${name}
    PROPERTIES ENVIRONMENT "SIGMAD_DATA_DIR=${SIGMAD_DATA_DIR}"
    DISCOVERY_TIMEOUT 60)
endfunction()

set(SIGMAD_DATA_DIR "${CMAKE_SOURCE_DIR}/data" CACHE PATH
    "Directory of the data files tests read (the repo's data/)")

add_subdirectory(unit)
add_subdirectory(integration)

if(SIGMAD_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
