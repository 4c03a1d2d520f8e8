# libFuzzer targets (clang only): the .bpt reader and arbitrary patch arrays, each through
# validation and the atlas. scripts/fuzz.sh builds them with the sanitizers and runs them.
foreach(target fuzz_bpt fuzz_model)
  add_executable(${target} ${target}.cpp)
  target_link_libraries(${target} PRIVATE nurbs_atlas_core)
  target_compile_options(${target} PRIVATE -fsanitize=fuzzer)
  target_link_options(${target} PRIVATE -fsanitize=fuzzer)
endforeach()
