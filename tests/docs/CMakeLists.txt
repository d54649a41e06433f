# The docs check (check_docs.py): every figure in README.md and docs/*.md
# comes from a command the page names; each page is one test, so they run
# in parallel, and the commands they share run once (the cache dir, emptied
# by docs_cache_reset before them). Python 3's standard library only.
# check_docs_selftest: the checker fails on drift and passes on no drift.
if(NOT Python3_Interpreter_FOUND)
  message(STATUS "docs check skipped: no python3")
  return()
endif()

add_test(NAME docs_check_selftest
         COMMAND ${Python3_EXECUTABLE}
                 ${CMAKE_CURRENT_SOURCE_DIR}/check_docs_selftest.py)
set_tests_properties(docs_check_selftest PROPERTIES TIMEOUT 60)

# The pages run sigmad, sigmactl and the benchmarks' binaries.
if(NOT TARGET sigmactl OR NOT TARGET sigmad OR NOT SIGMAD_BUILD_BENCHMARKS)
  message(STATUS "docs check of the pages skipped: needs sigmad, sigmactl "
                 "and SIGMAD_BUILD_BENCHMARKS")
  return()
endif()

set(docs_cache "${CMAKE_BINARY_DIR}/docs-check-cache")
add_test(NAME docs_cache_reset COMMAND ${CMAKE_COMMAND} -E rm -rf ${docs_cache})
set_tests_properties(docs_cache_reset PROPERTIES FIXTURES_SETUP docs_cache)

file(GLOB docs_pages RELATIVE ${CMAKE_SOURCE_DIR} CONFIGURE_DEPENDS
     ${CMAKE_SOURCE_DIR}/docs/*.md)
foreach(page README.md ${docs_pages})
  get_filename_component(stem ${page} NAME_WE)
  add_test(NAME docs_${stem}
           COMMAND ${Python3_EXECUTABLE}
                   ${CMAKE_CURRENT_SOURCE_DIR}/check_docs.py
                   ${CMAKE_SOURCE_DIR} ${CMAKE_BINARY_DIR}/bin ${page}
                   --cache-dir ${docs_cache})
  set_tests_properties(docs_${stem} PROPERTIES
    TIMEOUT 900 FIXTURES_REQUIRED docs_cache LABELS docs)
endforeach()
