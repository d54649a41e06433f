# A project outside sigmad's tree that uses the installed engine:
#   cmake -S examples/consumer -B build-consumer -DCMAKE_PREFIX_PATH=<prefix>
cmake_minimum_required(VERSION 3.22)
project(sigmad_consumer LANGUAGES CXX)

find_package(sigmad 0.1 REQUIRED)

add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE sigmad::core)
