# The layers of libblocksim, each an object library whose sources see only the headers of
# their own layer and of the layers below it: an include that runs upward does not
# compile ("No such file or directory"). Each layer gets an include root of its own,
# ${CMAKE_BINARY_DIR}/layers/<name>, holding links to the folders it may include from;
# the sources include as everywhere else ("framework/core/block.hpp"). The layers' objects
# make the one shared libblocksim (blocksim_lib), so plugins and the built-in blocks share
# one copy of the framework.
#
#   blocksim_layer(<name> FOLDERS <folders...> [SOURCES <globs...>] [DEPENDS <layers...>]
#                  [LIBS <targets...>])
#
# FOLDERS are the layer's own folders (relative to the source tree), SOURCES its .cpp
# globs (default: FOLDERS/*.cpp), DEPENDS the layers directly below it: a layer sees its
# own folders and those of every layer below it, directly or not. LIBS are the external
# libraries whose headers its sources include (linked into libblocksim separately). The
# DEPENDS edges are also the layers' links, so `cmake --graphviz` draws the layer picture.
function(blocksim_layer name)
  cmake_parse_arguments(L "" "" "FOLDERS;SOURCES;DEPENDS;LIBS" ${ARGN})
  set(sees ${L_FOLDERS})
  foreach(dep IN LISTS L_DEPENDS)
    get_property(below GLOBAL PROPERTY BLOCKSIM_LAYER_${dep}_SEES)
    if(NOT below)
      message(FATAL_ERROR "blocksim_layer(${name}): layer ${dep} is not defined (define the layers bottom up)")
    endif()
    list(APPEND sees ${below})
  endforeach()
  list(REMOVE_DUPLICATES sees)
  set_property(GLOBAL PROPERTY BLOCKSIM_LAYER_${name}_SEES ${sees})
  set(farm ${CMAKE_BINARY_DIR}/layers/${name})
  file(REMOVE_RECURSE ${farm})
  foreach(dir IN LISTS sees)
    get_filename_component(parent ${farm}/${dir} DIRECTORY)
    file(MAKE_DIRECTORY ${parent})
    file(CREATE_LINK ${CMAKE_SOURCE_DIR}/${dir} ${farm}/${dir} SYMBOLIC)
  endforeach()
  if(NOT L_SOURCES)
    foreach(dir IN LISTS L_FOLDERS)
      list(APPEND L_SOURCES ${dir}/*.cpp)
    endforeach()
  endif()
  set(sources "")
  foreach(glob IN LISTS L_SOURCES)
    file(GLOB found CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/${glob})
    list(APPEND sources ${found})
  endforeach()
  add_library(blocksim_${name} OBJECT ${sources})
  target_include_directories(blocksim_${name} PRIVATE ${farm})
  foreach(dep IN LISTS L_DEPENDS)
    # An object library linked to another adds no objects: the edge is for the graph and
    # the build order; libblocksim takes every layer's objects itself.
    target_link_libraries(blocksim_${name} PRIVATE blocksim_${dep})
  endforeach()
  target_link_libraries(blocksim_${name} PRIVATE Eigen3::Eigen nlohmann_json::nlohmann_json ${L_LIBS})
  target_compile_definitions(blocksim_${name} PRIVATE BLOCKSIM_VERSION="${PROJECT_VERSION}")
  if(BLOCKSIM_PCH)
    # One precompiled header for every layer, made by the first: each would otherwise
    # compile the same Eigen and nlohmann-json headers again (about 20 s of CPU each at -O3).
    # A layer whose flags make the header unusable for it (gcc checks) parses the headers.
    get_property(pch_owner GLOBAL PROPERTY BLOCKSIM_LAYER_PCH)
    if(pch_owner)
      target_precompile_headers(blocksim_${name} REUSE_FROM ${pch_owner})
    else()
      target_precompile_headers(blocksim_${name} PRIVATE <algorithm> <functional> <map> <memory> <string> <vector>
                                <Eigen/Dense> <nlohmann/json.hpp>)
      set_property(GLOBAL PROPERTY BLOCKSIM_LAYER_PCH blocksim_${name})
    endif()
  endif()
  if(BLOCKSIM_FUZZ)
    # The fuzzer's coverage: every file counts its edges (the coverage libFuzzer steers by).
    target_compile_options(blocksim_${name} PRIVATE -fsanitize-coverage=inline-8bit-counters,pc-table)
  endif()
  set_property(GLOBAL APPEND PROPERTY BLOCKSIM_LAYER_TARGETS blocksim_${name})
  set_property(GLOBAL APPEND PROPERTY BLOCKSIM_LAYER_NODES "  ${name} [label=\"${name}\\n${L_FOLDERS}/\"]")
  foreach(dep IN LISTS L_DEPENDS)
    set_property(GLOBAL APPEND PROPERTY BLOCKSIM_LAYER_EDGES "  ${name} -> ${dep}")
  endforeach()
endfunction()

# Writes the layer picture as Graphviz DOT to `file`: a node per layer with its folders, an
# edge to each layer it depends on directly (docs/architecture.md shows it rendered;
# scripts/architecture.sh redraws it and a test checks the committed copy is current).
function(blocksim_write_layer_graph file)
  get_property(nodes GLOBAL PROPERTY BLOCKSIM_LAYER_NODES)
  get_property(edges GLOBAL PROPERTY BLOCKSIM_LAYER_EDGES)
  list(JOIN nodes "\n" nodes)
  list(JOIN edges "\n" edges)
  file(WRITE ${file} "// The layers of libblocksim and what each depends on (written by CMake from\n"
                     "// cmake/BlocksimLayers.cmake's blocksim_layer calls; app/ sits on all of them).\n"
                     "digraph layers {\n  rankdir=TB\n  node [shape=box, fontname=\"DejaVu Sans\"]\n"
                     "${nodes}\n${edges}\n}\n")
endfunction()
