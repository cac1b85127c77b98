add_executable(diagram_fuzzer diagram_fuzzer.cpp)
target_link_libraries(diagram_fuzzer PRIVATE blocksim_lib)
target_compile_options(diagram_fuzzer PRIVATE -fsanitize=fuzzer-no-link)
target_link_options(diagram_fuzzer PRIVATE -fsanitize=fuzzer)
