find_package(GTest REQUIRED)
include(GoogleTest)

file(GLOB BLOCKSIM_TEST_SOURCES CONFIGURE_DEPENDS *_test.cpp)
list(REMOVE_ITEM BLOCKSIM_TEST_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/rhs_allocation_test.cpp)
if(BLOCKSIM_TEST_SUBSET)
  list(TRANSFORM BLOCKSIM_TEST_SUBSET REPLACE "(.+)" "${CMAKE_CURRENT_SOURCE_DIR}/\\1_test.cpp" OUTPUT_VARIABLE subset)
  foreach(f ${subset})
    if(NOT f IN_LIST BLOCKSIM_TEST_SOURCES)
      message(FATAL_ERROR "BLOCKSIM_TEST_SUBSET: no test file ${f}")
    endif()
  endforeach()
  set(BLOCKSIM_TEST_SOURCES ${subset})
endif()
add_executable(blocksim_tests ${BLOCKSIM_TEST_SOURCES})
if(BLOCKSIM_TEST_OPT)
  target_compile_options(blocksim_tests PRIVATE ${BLOCKSIM_TEST_OPT})
endif()
if(BLOCKSIM_PCH)
  target_precompile_headers(blocksim_tests PRIVATE <gmock/gmock.h> <gtest/gtest.h> <filesystem> <fstream> <string> <vector>
                            <Eigen/Dense> <nlohmann/json.hpp>)
endif()
target_link_libraries(blocksim_tests PRIVATE blocksim_app GTest::gmock GTest::gtest_main ${BLOCKSIM_SUNDIALS_NVECSERIAL})
target_compile_definitions(blocksim_tests PRIVATE
  BLOCKSIM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  BLOCKSIM_EXE="$<TARGET_FILE:blocksim>")
add_dependencies(blocksim_tests blocksim)
gtest_discover_tests(blocksim_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)

# Counts heap allocations around right-hand-side calls: its own binary, because it
# replaces the global operator new.
if(NOT BLOCKSIM_TEST_SUBSET)
  add_executable(rhs_allocation_test rhs_allocation_test.cpp)
  target_link_libraries(rhs_allocation_test PRIVATE blocksim_lib GTest::gtest_main)
  target_compile_definitions(rhs_allocation_test PRIVATE BLOCKSIM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  gtest_discover_tests(rhs_allocation_test DISCOVERY_TIMEOUT 60)
endif()

# Plugins the plugin tests load (one per failure mode, and one that works).
foreach(p good_plugin duplicate_plugin throwing_plugin no_entry_plugin wrong_version_plugin)
  add_library(${p} MODULE plugins/${p}.cpp)
  target_link_libraries(${p} PRIVATE blocksim_lib)
  add_dependencies(blocksim_tests ${p})
  string(TOUPPER ${p} P)
  target_compile_definitions(blocksim_tests PRIVATE ${P}_PATH="$<TARGET_FILE:${p}>")
endforeach()
target_compile_definitions(blocksim_tests PRIVATE
  BLOCKSIM_BINARY_DIR="${PROJECT_BINARY_DIR}" BLOCKSIM_CXX_COMPILER="${CMAKE_CXX_COMPILER}")

# The example plugin, built in-tree too (its types are part of the schema test).
add_library(example_dc_motor_plugin MODULE ${PROJECT_SOURCE_DIR}/examples/plugin/dc_motor.cpp)
target_link_libraries(example_dc_motor_plugin PRIVATE blocksim_lib)

# `blocksim schema` checked with a real JSON Schema validator (Debian's python3-jsonschema):
# every shipped diagram passes, bad diagrams the schema can see fail.
add_test(NAME Schema.ShippedDiagramsPassAndBadOnesFail
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/schema_check.py $<TARGET_FILE:blocksim>
                 ${PROJECT_SOURCE_DIR} $<TARGET_FILE:example_dc_motor_plugin>)

# The generated reference pages (docs/reference/) are what the program prints.
add_test(NAME Docs.ReferenceIsGenerated
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/reference_check.py $<TARGET_FILE:blocksim>
                 ${PROJECT_SOURCE_DIR})

# Results files read by the readers users have (Debian's python3-h5py, python3-scipy):
# every value equal to the CSV's, decimation, and a run killed with SIGKILL.
add_test(NAME Results.ReadersSeeTheSameBitsAndAKilledRunIsReadable
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/results_readers_check.py $<TARGET_FILE:blocksim>
                 ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/results_readers)
set_tests_properties(Results.ReadersSeeTheSameBitsAndAKilledRunIsReadable PROPERTIES TIMEOUT 300)

# A sweep's summary.h5 read with h5py against its summary.csv, bit for bit; a sweep killed
# with SIGKILL keeps whole rows and --resume completes it to the same bytes.
add_test(NAME Sweeps.ReadersSeeTheSameBitsAndAKilledSweepResumes
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/sweep_readers_check.py $<TARGET_FILE:blocksim>
                 ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/sweep_readers)
set_tests_properties(Sweeps.ReadersSeeTheSameBitsAndAKilledSweepResumes PROPERTIES TIMEOUT 300)

# examples/slurm/ on a real single-node Slurm cluster started by the script on localhost:
# a job array of shards and a dependent merge job give the local sweep's summary. Exit 77
# (the daemons cannot start here: not root, no slurm-wlm) is reported as skipped.
add_test(NAME Sweeps.SlurmJobArrayAndMergeGiveTheLocalSummary
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/slurm_check.sh $<TARGET_FILE:blocksim> ${PROJECT_SOURCE_DIR}
                 ${CMAKE_CURRENT_BINARY_DIR}/slurm_check)
set_tests_properties(Sweeps.SlurmJobArrayAndMergeGiveTheLocalSummary PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 400 RUN_SERIAL TRUE)

# The layers hold (cmake/BlocksimLayers.cmake): a source of a layer that includes a header
# of a layer above it does not compile, one that includes a header from below does. Each
# probe is a one-line source built with its layer's include root; the tests build them.
if(NOT BLOCKSIM_TEST_SUBSET)
  set(upward core_to_solve solve_to_output output_to_loader blocks_to_loader loader_to_blocks)
  set(downward core_to_core blocks_to_solve sweep_to_loader)
  foreach(probe IN LISTS upward downward)
    string(REGEX MATCH "^[a-z]+" layer ${probe})
    add_library(layer_probe_${probe} OBJECT EXCLUDE_FROM_ALL layers/${probe}.cpp)
    target_include_directories(layer_probe_${probe} PRIVATE ${CMAKE_BINARY_DIR}/layers/${layer})
    target_link_libraries(layer_probe_${probe} PRIVATE Eigen3::Eigen nlohmann_json::nlohmann_json)
    if(probe IN_LIST upward)
      set(name Layers.AnUpwardIncludeFailsToBuild.${probe})
    else()
      set(name Layers.AnIncludeFromBelowBuilds.${probe})
    endif()
    add_test(NAME ${name} COMMAND ${CMAKE_COMMAND} --build ${CMAKE_BINARY_DIR} --target layer_probe_${probe})
    # One build at a time in the build tree.
    set_tests_properties(${name} PROPERTIES RESOURCE_LOCK build_tree)
    if(probe IN_LIST upward)
      set_tests_properties(${name} PROPERTIES PASS_REGULAR_EXPRESSION "No such file or directory|file not found")  # gcc | clang
    endif()
  endforeach()
  # docs/layers.dot (rendered in docs/architecture.md) is the picture this build makes.
  add_test(NAME Layers.ThePictureIsTheBuilds
           COMMAND ${CMAKE_COMMAND} -E compare_files ${CMAKE_BINARY_DIR}/layers.dot ${PROJECT_SOURCE_DIR}/docs/layers.dot)
endif()

