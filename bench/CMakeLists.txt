# A plain timing program: every figure it prints is a ratio or a count measured in the
# same run, so a noisy shared machine shifts both sides alike. One file per section.
file(GLOB BLOCKSIM_BENCH_SECTIONS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/s[0-9][0-9]_*.cpp)
add_executable(blocksim_bench main.cpp bench_support.cpp ${BLOCKSIM_BENCH_SECTIONS})
target_link_libraries(blocksim_bench PRIVATE blocksim_lib)
target_include_directories(blocksim_bench PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(blocksim_bench PRIVATE BLOCKSIM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                           BLOCKSIM_EXE="$<TARGET_FILE:blocksim>"
                           BLOCKSIM_SUNDIALS_USED="${BLOCKSIM_SUNDIALS_USED}-${SUNDIALS_VERSION}")
add_dependencies(blocksim_bench blocksim)
