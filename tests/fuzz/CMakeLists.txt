# Fuzz targets of the parsers. With clang and -DCULSM_FUZZ=ON they link libFuzzer (coverage-guided
# fuzzing: tests/fuzz/run.sh); otherwise they link replay.cpp, and ctest replays the kept corpus
# (tests/fuzz/corpus/<target>/) as a regression test, under the sanitizers of the build.
foreach(target fuzz_data_file fuzz_script)
  if(CULSM_FUZZ)
    add_executable(${target} ${target}.cpp)
    target_compile_options(${target} PRIVATE -fsanitize=fuzzer)
    target_link_options(${target} PRIVATE -fsanitize=fuzzer)
  else()
    add_executable(${target} ${target}.cpp replay.cpp)
  endif()
  target_link_libraries(${target} PRIVATE culsm_core)
  add_test(NAME ${target}_corpus COMMAND ${target} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${target}
           ${CMAKE_SOURCE_DIR}/tests/culsm/malformed)
endforeach()
