# fuzz_dispatch: a libFuzzer target feeding bytes through the daemon's path
# (LineFramer -> Dispatcher -> Service); see README.md here. Configured with
# -DSIGMAD_FUZZ=ON and clang; scripts/fuzz.sh does that in build-fuzz/.
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "SIGMAD_FUZZ needs clang++ (libFuzzer), not "
          "${CMAKE_CXX_COMPILER_ID}: configure with "
          "-DCMAKE_CXX_COMPILER=clang++ in a build directory of its own")
endif()

set(SIGMAD_FUZZ_SANITIZERS "address,undefined" CACHE STRING
    "Sanitizers of the fuzz build, besides libFuzzer's coverage")
option(SIGMAD_FUZZ_WERROR "Keep -Werror on the libraries in the fuzz build"
       ON)

# UB aborts (libFuzzer then saves the input) instead of printing and going on.
set(SIGMAD_FUZZ_COMPILE_FLAGS -fsanitize=${SIGMAD_FUZZ_SANITIZERS}
    -fno-sanitize-recover=all -fno-omit-frame-pointer
    -fsanitize-coverage-ignorelist=${CMAKE_CURRENT_SOURCE_DIR}/coverage_ignorelist.txt)

# sigmad_server as the target links it: its sources, include directories and
# libraries. The TCP transport is a library of its own (sigmad_transport),
# which the target does not use: Boost 1.74's Asio offers no coroutines
# (co_spawn, awaitable) to clang with libstdc++, so tcp_connection.cpp does
# not compile with clang here.
# Imported targets are seen in the directory that found them only.
find_package(Boost 1.74 REQUIRED)
get_target_property(server_dir sigmad_server SOURCE_DIR)
get_target_property(server_sources sigmad_server SOURCES)
get_target_property(server_libraries sigmad_server LINK_LIBRARIES)
set(fuzz_server_sources)
foreach(source ${server_sources})
  if(NOT IS_ABSOLUTE "${source}")
    set(source "${server_dir}/${source}")
  endif()
  list(APPEND fuzz_server_sources "${source}")
endforeach()
add_library(sigmad_fuzz_server STATIC ${fuzz_server_sources})
target_include_directories(sigmad_fuzz_server PUBLIC ${server_dir})
target_link_libraries(sigmad_fuzz_server PUBLIC ${server_libraries})
target_compile_features(sigmad_fuzz_server PUBLIC cxx_std_20)

# The libraries the target needs get coverage instrumentation without
# libFuzzer's main; whatever links them links the sanitizer runtimes.
foreach(lib sigmad_core sigmad_proto sigmad_fuzz_server)
  target_compile_options(${lib} PRIVATE -fsanitize=fuzzer-no-link
                         ${SIGMAD_FUZZ_COMPILE_FLAGS})
  target_link_options(${lib} INTERFACE -fsanitize=${SIGMAD_FUZZ_SANITIZERS})
  if(NOT SIGMAD_FUZZ_WERROR)
    target_compile_options(${lib} PRIVATE -Wno-error)
  endif()
endforeach()

# A libFuzzer executable of fuzz_dispatch.cpp linking the libraries after
# the name.
function(sigmad_add_fuzzer name)
  add_executable(${name} fuzz_dispatch.cpp)
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer
                         ${SIGMAD_FUZZ_COMPILE_FLAGS})
  target_link_options(${name} PRIVATE -fsanitize=fuzzer
                      -fsanitize=${SIGMAD_FUZZ_SANITIZERS})
  target_link_libraries(${name} PRIVATE ${ARGN} spdlog::spdlog sigmad_warnings)
endfunction()

sigmad_add_fuzzer(fuzz_dispatch sigmad_fuzz_server)

# fuzz_parse: the same harness with the protocol's parameter parsers as the
# handlers instead of the service (no threads, no state): many times faster.
sigmad_add_fuzzer(fuzz_parse sigmad_proto)
target_compile_definitions(fuzz_parse PRIVATE SIGMAD_FUZZ_PARSE_ONLY)
