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

# docker/k8s parses and agrees with itself and the Dockerfile (names, ports,
# paths, user, token), and its client Job's script runs over three local
# daemons; needs python3 with PyYAML (python3-yaml).
find_package(Python3 COMPONENTS Interpreter)
if(Python3_Interpreter_FOUND)
  execute_process(COMMAND ${Python3_EXECUTABLE} -c "import yaml"
                  RESULT_VARIABLE SIGMAD_PYYAML_RC OUTPUT_QUIET ERROR_QUIET)
endif()
if(Python3_Interpreter_FOUND AND SIGMAD_PYYAML_RC EQUAL 0)
  add_test(NAME k8s_manifests
           COMMAND ${Python3_EXECUTABLE}
                   ${CMAKE_CURRENT_SOURCE_DIR}/k8s/check_manifests.py
                   ${CMAKE_SOURCE_DIR})
  set_tests_properties(k8s_manifests PROPERTIES TIMEOUT 60)
  # learn-job.yaml's exact script over three local daemons.
  if(TARGET sigmad)
    add_test(NAME k8s_learn_job
             COMMAND ${Python3_EXECUTABLE}
                     ${CMAKE_CURRENT_SOURCE_DIR}/k8s/run_learn_job.py
                     ${CMAKE_SOURCE_DIR} $<TARGET_FILE:sigmad>
                     $<TARGET_FILE:sigmactl>)
    set_tests_properties(k8s_learn_job PROPERTIES TIMEOUT 300)
  endif()
else()
  message(STATUS "k8s tests skipped: no python3 with PyYAML")
endif()
