# An out-of-tree block plugin: builds against an installed blocksim.
#   cmake -S examples/plugin -B build-plugin -DCMAKE_PREFIX_PATH=<blocksim prefix>
#   cmake --build build-plugin
#   blocksim run examples/plugin/dc_motor_step.json --plugin build-plugin/libdc_motor.so
cmake_minimum_required(VERSION 3.20)
project(blocksim_dc_motor_plugin LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(blocksim 0.1 REQUIRED)

add_library(dc_motor MODULE dc_motor.cpp)
target_link_libraries(dc_motor PRIVATE blocksim::blocksim)
target_compile_options(dc_motor PRIVATE -Wall -Wextra)
