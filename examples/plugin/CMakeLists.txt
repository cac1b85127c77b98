# An out-of-tree block plugin: builds against an installed blocksim, or a build tree.
#   cmake -S examples/plugin -B build-plugin -DCMAKE_PREFIX_PATH=<blocksim prefix>
#     (or -Dblocksim_DIR=<blocksim build folder>)
#   cmake --build build-plugin
#   blocksim run examples/plugin/dc_motor_step.json --plugin build-plugin/libdc_motor.so
# blocksim::blocksim brings its include path, its dependencies and C++20.
cmake_minimum_required(VERSION 3.20)
project(blocksim_dc_motor_plugin LANGUAGES CXX)

find_package(blocksim 0.1 REQUIRED)

add_library(dc_motor MODULE dc_motor.cpp)
target_link_libraries(dc_motor PRIVATE blocksim::blocksim)
target_compile_options(dc_motor PRIVATE -Wall -Wextra)
