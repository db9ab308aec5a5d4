# libFuzzer targets (clang; configured with -DHRCPLAN_FUZZ=ON, which also
# instruments every library for coverage). tools/fuzz.sh builds and runs them.
foreach(name parse events journal trace)
  add_executable(fuzz_${name} fuzz_${name}.cpp)
  target_link_libraries(fuzz_${name} PRIVATE hrcplan_cli)
  target_compile_definitions(fuzz_${name} PRIVATE HRCPLAN_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_include_directories(fuzz_${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
endforeach()
