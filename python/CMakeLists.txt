# The Python package blocksim: the pybind11 module blocksim._core (src/core_module.cpp) and
# the pure-Python layer (blocksim/*.py), put together in <build>/python/blocksim so that
# PYTHONPATH=<build>/python imports it; `cmake --install` puts it where Debian's python3
# finds it (lib/python3/dist-packages under the prefix).
find_package(Python3 REQUIRED COMPONENTS Interpreter Development.Module)
find_package(pybind11 2.6 CONFIG REQUIRED)  # Debian's pybind11-dev
set(BLOCKSIM_PYTHON_DIR ${CMAKE_BINARY_DIR}/python/blocksim)
pybind11_add_module(blocksim_python_core MODULE NO_EXTRAS src/core_module.cpp src/python_block.cpp)  # no LTO: links in seconds
target_link_libraries(blocksim_python_core PRIVATE blocksim_app)
set_target_properties(blocksim_python_core PROPERTIES OUTPUT_NAME _core LIBRARY_OUTPUT_DIRECTORY ${BLOCKSIM_PYTHON_DIR}
                      INSTALL_RPATH "$ORIGIN/../../..")
file(GLOB BLOCKSIM_PYTHON_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/blocksim/*.py
     ${CMAKE_CURRENT_SOURCE_DIR}/blocksim/*.pyi ${CMAKE_CURRENT_SOURCE_DIR}/blocksim/py.typed)
foreach(f ${BLOCKSIM_PYTHON_SOURCES})
  get_filename_component(n ${f} NAME)
  configure_file(${f} ${BLOCKSIM_PYTHON_DIR}/${n} COPYONLY)
endforeach()
# Debian's python3 looks in /usr/lib/python3/dist-packages (its own packages) and in
# /usr/local/lib/python3.X/dist-packages (the administrator's).
if(CMAKE_INSTALL_PREFIX STREQUAL "/usr")
  set(_blocksim_py_dir lib/python3/dist-packages)
else()
  set(_blocksim_py_dir lib/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/dist-packages)
endif()
set(BLOCKSIM_PYTHON_INSTALL_DIR ${_blocksim_py_dir} CACHE STRING "Where cmake --install puts the Python package (under the prefix)")
install(TARGETS blocksim_python_core LIBRARY DESTINATION ${BLOCKSIM_PYTHON_INSTALL_DIR}/blocksim)
install(FILES ${BLOCKSIM_PYTHON_SOURCES} DESTINATION ${BLOCKSIM_PYTHON_INSTALL_DIR}/blocksim)

# The package's tests (pytest, Debian's python3-pytest), one ctest entry: the build-tree
# package and the command-line program they compare against.
if(BLOCKSIM_BUILD_TESTS)
  add_test(NAME Python.Pytest COMMAND /usr/bin/python3 -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/tests)
  set_tests_properties(Python.Pytest PROPERTIES
    ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}/python;BLOCKSIM_EXE=$<TARGET_FILE:blocksim>;BLOCKSIM_SOURCE_DIR=${CMAKE_SOURCE_DIR};BLOCKSIM_BINARY_DIR=${CMAKE_BINARY_DIR};BLOCKSIM_PYTHON_INSTALL_DIR=${BLOCKSIM_PYTHON_INSTALL_DIR};PYDEVD_DISABLE_FILE_VALIDATION=1")
endif()
