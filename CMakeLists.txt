cmake_minimum_required(VERSION 3.20)
project(blocksim VERSION 0.1.0 LANGUAGES C CXX)  # C: FindHDF5 probes with the C compiler

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)  # for clang-tidy (scripts/lint.sh)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
include(GNUInstallDirs)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(BLOCKSIM_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(BLOCKSIM_TSAN "Build with ThreadSanitizer" OFF)
option(BLOCKSIM_BUILD_TESTS "Build the GoogleTest suite" ON)
option(BLOCKSIM_BUILD_BENCH "Build the benchmarks" ON)
option(BLOCKSIM_PYTHON "Build the Python package (python/, pybind11)" ON)
option(BLOCKSIM_FUZZ "Also build the libFuzzer target (clang only; implies BLOCKSIM_SANITIZE)" OFF)
option(BLOCKSIM_PCH "Precompile the external headers (Eigen, nlohmann-json, GoogleTest)" ON)
# The tests exercise the library; their own code needs little optimisation. At -O1 a test
# file compiles in two thirds of the time it takes at -O3 (tests/stability_test.cpp, gcc:
# 44 s against 65 s); the sanitizer builds use -O0, half of -O1's time under clang ASan
# (40 s against 88 s). Empty: the build type's flags.
set(BLOCKSIM_TEST_OPT "-O1" CACHE STRING "Optimisation flag for the test programs")
# A subset of tests/*_test.cpp (file names without _test.cpp) for builds that run only
# some tests, such as the ThreadSanitizer job. Empty: all of them.
set(BLOCKSIM_TEST_SUBSET "" CACHE STRING "Build only these test files (names without _test.cpp)")
if(BLOCKSIM_FUZZ)
  set(BLOCKSIM_SANITIZE ON)
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
include(cmake/BlocksimSundials.cmake)  # BLOCKSIM_SUNDIALS: the optimised build or Debian's
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(HDF5 REQUIRED COMPONENTS C)  # Debian's libhdf5-dev (serial)
find_package(OpenSSL 3 REQUIRED COMPONENTS Crypto)  # libssl-dev: SHA-256 of the files a run read
find_package(muparser 2.3 REQUIRED)  # libmuparser-dev: the expression and ode blocks
find_package(orocos_kdl 1.4 REQUIRED)  # liborocos-kdl-dev: the dynamics of URDF arms
find_package(urdfdom REQUIRED)  # liburdfdom-dev: reading URDF files
find_package(PkgConfig REQUIRED)
pkg_check_modules(MATIO REQUIRED IMPORTED_TARGET matio>=1.5.17)  # libmatio-dev: MAT-files (no CMake config)

add_compile_options(-Wall -Wextra)
# GCC 12 reports a false -Wrestrict inside libstdc++'s string concatenation at -O2
# (GCC bug 105329); it says nothing about our code. The same inlined concatenations
# ("y" + std::to_string(i), "/" + std::string(key)) draw false -Wstringop-overflow and
# -Warray-bounds reports from char_traits.h at -O1 and above (17 in a full build, all in
# libstdc++'s memcpy of a std::string), so those two are off for GCC 12 as well. The
# sanitizer builds (clang) keep clang's own -Warray-bounds, and AddressSanitizer checks
# every access at run time.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  add_compile_options(-Wno-restrict -Wno-stringop-overflow -Wno-array-bounds)
endif()
if(BLOCKSIM_FUZZ AND NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "BLOCKSIM_FUZZ needs clang (cmake -DCMAKE_CXX_COMPILER=clang++-14)")
endif()
if(BLOCKSIM_TSAN)
  add_compile_options(-fsanitize=thread -fno-omit-frame-pointer)
  add_link_options(-fsanitize=thread)
elseif(BLOCKSIM_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

# --- libblocksim: the engine (framework/) and the block library (blocks/) -----
# Layers, each linking (including) only those below it (cmake/BlocksimLayers.cmake):
#   core      block API, parameters, registry, diagnostics, JSON paths, text files, plugins
#   solve     settings, compiled diagram, integrators, run context, simulator, dense
#             output, sample times, discrete and sampled blocks, the result-sink interface
#             and the writer thread
#   output    the results files (CSV, HDF5, MAT), the results folder, files written safely
#   loader    parsing, flattening, overrides, building a diagram, the schema
#   blocks    the block library (generic, discrete, equations, arm and its models)
#   analysis  linearization, stiffness, comparisons, Jacobian checks, the paper's stability
#   sweep     sweeps and Monte Carlo
# The command line (app/) sits on all of them.
include(cmake/BlocksimLayers.cmake)
blocksim_layer(core FOLDERS framework/core LIBS OpenSSL::Crypto)
blocksim_layer(solve FOLDERS framework/solve DEPENDS core LIBS ${BLOCKSIM_SUNDIALS_LIBS})
blocksim_layer(output FOLDERS framework/output DEPENDS solve LIBS HDF5::HDF5 PkgConfig::MATIO)
blocksim_layer(loader FOLDERS framework/loader DEPENDS output)
blocksim_layer(blocks FOLDERS blocks SOURCES blocks/*.cpp blocks/*/*.cpp blocks/arm/model/*.cpp DEPENDS solve
               LIBS urdfdom::urdfdom_model muparser::muparser ${orocos_kdl_LIBRARIES} HDF5::HDF5)
blocksim_layer(analysis FOLDERS framework/analysis DEPENDS output blocks
               LIBS urdfdom::urdfdom_model muparser::muparser ${orocos_kdl_LIBRARIES})
blocksim_layer(sweep FOLDERS framework/sweep DEPENDS loader)
blocksim_write_layer_graph(${CMAKE_BINARY_DIR}/layers.dot)
get_property(BLOCKSIM_LAYER_TARGETS GLOBAL PROPERTY BLOCKSIM_LAYER_TARGETS)
set(BLOCKSIM_LAYER_OBJECTS "")
foreach(layer IN LISTS BLOCKSIM_LAYER_TARGETS)
  list(APPEND BLOCKSIM_LAYER_OBJECTS $<TARGET_OBJECTS:${layer}>)
endforeach()
add_library(blocksim_lib SHARED ${BLOCKSIM_LAYER_OBJECTS})
add_library(blocksim::blocksim ALIAS blocksim_lib)
# Our SUNDIALS vector kernels must round as the library's: no fused multiply-add.
set_source_files_properties(framework/solve/serial_vector_ops.cpp framework/solve/dense_output.cpp PROPERTIES COMPILE_OPTIONS -ffp-contract=off
                            SKIP_PRECOMPILE_HEADERS ON)
# The loader's files also report their comparisons to the fuzzer (trace-cmp, which
# -fsanitize=fuzzer-no-link adds everywhere): on the numerical paths those callbacks cost
# the sanitizer suite linking this library ~20 %, so only the input-handling files have them.
# The tests are not instrumented; the sanitizer runtime has no-op hooks for them.
if(BLOCKSIM_FUZZ)
  file(GLOB BLOCKSIM_LOADER_SOURCES CONFIGURE_DEPENDS framework/loader/*.cpp blocks/equations/*.cpp)
  set_property(SOURCE ${BLOCKSIM_LOADER_SOURCES} framework/core/params.cpp framework/core/registry.cpp framework/core/json_path.cpp
               framework/solve/settings.cpp framework/solve/sample_times.cpp framework/core/plugin.cpp
               APPEND PROPERTY COMPILE_OPTIONS -fsanitize-coverage=trace-cmp)
endif()
set_target_properties(blocksim_lib PROPERTIES OUTPUT_NAME blocksim EXPORT_NAME blocksim
                      VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR})
target_include_directories(blocksim_lib PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/blocksim>)
target_link_libraries(blocksim_lib
  PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json ${orocos_kdl_LIBRARIES} ${CMAKE_DL_LIBS}
  PRIVATE urdfdom::urdfdom_model ${BLOCKSIM_SUNDIALS_LIBS} HDF5::HDF5 PkgConfig::MATIO OpenSSL::Crypto
          muparser::muparser)
# The optimised SUNDIALS is linked in as archives: its symbols stay inside libblocksim, so a
# plugin or a program that links Debian's shared SUNDIALS gets its own copy, not ours.
if(BLOCKSIM_SUNDIALS_USED STREQUAL "source")
  target_link_options(blocksim_lib PRIVATE "LINKER:--exclude-libs,ALL")
else()
  # Debian's -O0 libraries: the integrator installs vector kernels of its own (serial_vector_ops.hpp).
  set_property(SOURCE framework/solve/sundials_integrator.cpp APPEND PROPERTY COMPILE_DEFINITIONS BLOCKSIM_SUNDIALS_UNOPTIMISED=1)
endif()
target_compile_definitions(blocksim_lib PUBLIC BLOCKSIM_VERSION="${PROJECT_VERSION}")
# The public headers are C++20: a plugin that links blocksim::blocksim compiles as C++20
# without saying so itself.
target_compile_features(blocksim_lib INTERFACE cxx_std_20)

# --- the command-line program -----------------------------------------------
# app/commands/ holds one file per subcommand (a Command, command.hpp); app/commands.cpp
# builds the parser from them and dispatches.
file(GLOB BLOCKSIM_COMMAND_SOURCES CONFIGURE_DEPENDS app/commands/*.cpp)
add_library(blocksim_app STATIC app/commands.cpp app/plot.cpp app/draw.cpp app/external_tool.cpp app/run_description_of.cpp
            ${BLOCKSIM_COMMAND_SOURCES})
# PIC: the Python module (python/) links it into a shared object.
set_target_properties(blocksim_app PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_link_libraries(blocksim_app PUBLIC blocksim_lib CLI11::CLI11)
# The command line runs once per command (options, reports, plot scripts): -O1 compiles it
# in about 70% of -O3's time (app/commands/run.cpp: 9.2 s against 12.7 s), which the
# main job's build is short of. The simulation itself is in libblocksim, at -O3.
target_compile_options(blocksim_app PRIVATE $<$<CONFIG:Release>:-O1>)
add_executable(blocksim app/main.cpp)
target_link_libraries(blocksim PRIVATE blocksim_app)
set_target_properties(blocksim PROPERTIES INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")

# --- installation: the program, the library, the public block API, a package config ---
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
set(BLOCKSIM_PUBLIC_HEADERS framework/core/block.hpp framework/core/params.hpp framework/core/param_list.hpp framework/core/registry.hpp
    framework/core/diagnostics.hpp framework/core/plugin.hpp)
install(FILES ${BLOCKSIM_PUBLIC_HEADERS} DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/blocksim/framework/core)
install(TARGETS blocksim_lib EXPORT blocksimTargets
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(TARGETS blocksim RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
# The paper's diagrams and the examples, so an installed blocksim can run them.
install(DIRECTORY diagrams/ DESTINATION ${CMAKE_INSTALL_DATADIR}/blocksim/diagrams)
install(DIRECTORY examples/ DESTINATION ${CMAKE_INSTALL_DATADIR}/blocksim/examples)
install(EXPORT blocksimTargets NAMESPACE blocksim:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/blocksim)
# The same targets from the build tree: a plugin builds against it with -Dblocksim_DIR=build
# (blocksimConfig.cmake below is written into the build tree too).
export(EXPORT blocksimTargets NAMESPACE blocksim:: FILE ${CMAKE_CURRENT_BINARY_DIR}/blocksimTargets.cmake)
configure_package_config_file(cmake/blocksimConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/blocksimConfig.cmake
                              INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/blocksim)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/blocksimConfigVersion.cmake
                                 COMPATIBILITY SameMajorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/blocksimConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/blocksimConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/blocksim)

if(BLOCKSIM_BUILD_TESTS AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/tests/CMakeLists.txt)
  enable_testing()
  add_subdirectory(tests)
endif()
# The Python package (python/). Not in the sanitizer builds: an instrumented module needs
# the sanitizer's runtime preloaded into python3.
if(BLOCKSIM_PYTHON AND NOT BLOCKSIM_SANITIZE AND NOT BLOCKSIM_TSAN)
  add_subdirectory(python)
endif()

if(BLOCKSIM_FUZZ)
  add_subdirectory(fuzz)
endif()
if(BLOCKSIM_BUILD_BENCH AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bench/CMakeLists.txt)
  add_subdirectory(bench)
endif()
