cmake_minimum_required(VERSION 3.20)
project(blocksim VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(BLOCKSIM_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(BLOCKSIM_BUILD_TESTS "Build the GoogleTest suite" ON)
option(BLOCKSIM_BUILD_BENCH "Build the benchmarks" ON)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(SUNDIALS 6 REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 REQUIRED)

add_compile_options(-Wall -Wextra)
# GCC 12 reports a false -Wrestrict inside libstdc++'s string concatenation at -O2
# (GCC bug 105329); it says nothing about our code.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  add_compile_options(-Wno-restrict)
endif()
if(BLOCKSIM_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

# --- the engine -------------------------------------------------------------
add_library(blocksim_framework
  framework/block.cpp
  framework/params.cpp
  framework/registry.cpp
  framework/diagnostics.cpp
  framework/settings.cpp
  framework/diagram_loader.cpp
  framework/compiled_diagram.cpp
  framework/integrator.cpp
  framework/cvode_integrator.cpp
  framework/fixed_step_integrator.cpp
  framework/simulator.cpp
  framework/results_writer.cpp
  framework/stiffness.cpp
  framework/comparison.cpp
)
target_include_directories(blocksim_framework PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(blocksim_framework
  PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json
  PRIVATE SUNDIALS::cvode_shared SUNDIALS::nvecserial_shared
          SUNDIALS::sunmatrixdense_shared SUNDIALS::sunlinsoldense_shared
          SUNDIALS::sunnonlinsolfixedpoint_shared SUNDIALS::sunnonlinsolnewton_shared)
target_compile_definitions(blocksim_framework PUBLIC BLOCKSIM_VERSION="${PROJECT_VERSION}")

# --- the block library ------------------------------------------------------
file(GLOB BLOCKSIM_BLOCK_SOURCES CONFIGURE_DEPENDS blocks/*.cpp blocks/model/*.cpp)
add_library(blocksim_blocks ${BLOCKSIM_BLOCK_SOURCES})
target_link_libraries(blocksim_blocks PUBLIC blocksim_framework)

# --- the command-line program -----------------------------------------------
add_library(blocksim_app app/commands.cpp app/plot.cpp)
target_link_libraries(blocksim_app PUBLIC blocksim_blocks CLI11::CLI11)
add_executable(blocksim app/main.cpp)
target_link_libraries(blocksim PRIVATE blocksim_app)

if(BLOCKSIM_BUILD_TESTS AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/tests/CMakeLists.txt)
  enable_testing()
  add_subdirectory(tests)
endif()
if(BLOCKSIM_BUILD_BENCH AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bench/CMakeLists.txt)
  add_subdirectory(bench)
endif()
