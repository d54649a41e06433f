cmake_minimum_required(VERSION 3.22)
project(sigmad VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(SIGMAD_SANITIZE "Build with AddressSanitizer and UBSan" OFF)
option(SIGMAD_BUILD_TESTS "Build the unit and integration tests" ON)
option(SIGMAD_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)
option(SIGMAD_FUZZ "Build the libFuzzer target (clang; tests/fuzz)" OFF)

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/bin")

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(SuiteSparse REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(spdlog REQUIRED)
find_package(CLI11 REQUIRED)

# Learning on MPI (sigmactl learn under mpirun / srun): on when OpenMPI's C++
# bindings' prerequisites are found; OFF builds exactly as without it.
find_package(MPI COMPONENTS CXX QUIET)
option(SIGMAD_WITH_MPI "sigmactl learn shards trajectories over MPI ranks"
       ${MPI_CXX_FOUND})
if(SIGMAD_WITH_MPI AND NOT MPI_CXX_FOUND)
  message(FATAL_ERROR "SIGMAD_WITH_MPI is ON but MPI (CXX) was not found")
endif()

# Warnings apply to our own targets only, through this interface library.
add_library(sigmad_warnings INTERFACE)
target_compile_options(sigmad_warnings INTERFACE -Wall -Wextra -Werror
  # GCC 12 at -O3 reports false -Wrestrict overlaps inside std::string
  # concatenation (GCC bug 105329); it finds nothing real here.
  $<$<CXX_COMPILER_ID:GNU>:-Wno-restrict>)
if(SIGMAD_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

add_subdirectory(common)
add_subdirectory(proto-json)
add_subdirectory(server)
add_subdirectory(client)

# The CMake package of the engine (sigmad::core).
include(CMakePackageConfigHelpers)
set(SIGMAD_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/sigmad)
install(EXPORT sigmadTargets NAMESPACE sigmad:: DESTINATION ${SIGMAD_CMAKE_DIR})
configure_package_config_file(cmake/sigmadConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/sigmadConfig.cmake
  INSTALL_DESTINATION ${SIGMAD_CMAKE_DIR})
write_basic_package_version_file(
  ${CMAKE_CURRENT_BINARY_DIR}/sigmadConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/sigmadConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/sigmadConfigVersion.cmake
              cmake/FindSuiteSparse.cmake
        DESTINATION ${SIGMAD_CMAKE_DIR})

if(SIGMAD_BUILD_TESTS)
  find_package(GTest REQUIRED)
  enable_testing()
  add_subdirectory(tests)
endif()

if(SIGMAD_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
