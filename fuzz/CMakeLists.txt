add_executable(diagram_fuzzer diagram_fuzzer.cpp)
target_link_libraries(diagram_fuzzer PRIVATE blocksim_lib)
target_compile_options(diagram_fuzzer PRIVATE -fsanitize=fuzzer-no-link)
target_link_options(diagram_fuzzer PRIVATE -fsanitize=fuzzer)

# URDF files through the arm model, and sweep specs through their parser and checks.
foreach(target urdf_fuzzer sweep_spec_fuzzer)
  add_executable(${target} ${target}.cpp)
  target_link_libraries(${target} PRIVATE blocksim_lib)
  target_compile_options(${target} PRIVATE -fsanitize=fuzzer-no-link)
  target_link_options(${target} PRIVATE -fsanitize=fuzzer)
endforeach()
