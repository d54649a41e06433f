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
# The first python3 found may lack PyYAML where Debian's has it (a pyenv
# shim before /usr/bin): take the first of the two that imports yaml.
find_package(Python3 COMPONENTS Interpreter)
set(SIGMAD_YAML_PYTHON "")
foreach(candidate ${Python3_EXECUTABLE} /usr/bin/python3)
  if(NOT SIGMAD_YAML_PYTHON AND EXISTS "${candidate}")
    execute_process(COMMAND ${candidate} -c "import yaml"
                    RESULT_VARIABLE yaml_rc OUTPUT_QUIET ERROR_QUIET)
    if(yaml_rc EQUAL 0)
      set(SIGMAD_YAML_PYTHON ${candidate})
    endif()
  endif()
endforeach()
if(SIGMAD_YAML_PYTHON)
  add_test(NAME k8s_manifests
           COMMAND ${SIGMAD_YAML_PYTHON}
                   ${CMAKE_CURRENT_SOURCE_DIR}/k8s/check_manifests.py
                   ${CMAKE_SOURCE_DIR})
  set_tests_properties(k8s_manifests PROPERTIES TIMEOUT 60)
  # learn-job.yaml's exact script over three local daemons.
  if(TARGET sigmad)
    add_test(NAME k8s_learn_job
             COMMAND ${SIGMAD_YAML_PYTHON}
                     ${CMAKE_CURRENT_SOURCE_DIR}/k8s/run_learn_job.py
                     ${CMAKE_SOURCE_DIR} $<TARGET_FILE:sigmad>
                     $<TARGET_FILE:sigmactl>)
    set_tests_properties(k8s_learn_job PROPERTIES TIMEOUT 300)
  endif()
else()
  message(STATUS "k8s tests skipped: no python3 with PyYAML")
endif()

# README.md and docs/ against what the binaries print (tests/docs).
add_subdirectory(docs)
