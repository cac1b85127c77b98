# A plain timing program: every figure it prints is a ratio or a count measured in the
# same run, so a noisy shared machine shifts both sides alike.
add_executable(blocksim_bench blocksim_bench.cpp)
target_link_libraries(blocksim_bench PRIVATE blocksim_lib)
target_compile_definitions(blocksim_bench PRIVATE BLOCKSIM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                           BLOCKSIM_EXE="$<TARGET_FILE:blocksim>"
                           BLOCKSIM_SUNDIALS_USED="${BLOCKSIM_SUNDIALS_USED}-${SUNDIALS_VERSION}")
add_dependencies(blocksim_bench blocksim)
