find_package(GTest REQUIRED)

add_executable(culsm_tests
  support.cpp
  test_spring_law.cpp
  test_oscillator.cpp
  test_lattice.cpp
  test_breaking.cpp
  test_determinism.cpp
  test_io.cpp
  test_gpu.cpp
)
target_link_libraries(culsm_tests PRIVATE culsm_core GTest::gtest_main)
target_compile_options(culsm_tests PRIVATE -Wall -Wextra -Wpedantic -Wshadow)
include(GoogleTest)
gtest_discover_tests(culsm_tests WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR} DISCOVERY_TIMEOUT 60)
