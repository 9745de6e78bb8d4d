# GoogleTest: the installed package, else its sources (GTEST_SOURCE_DIR, e.g. /usr/src/googletest,
# for machines that have the sources but no built library).
find_package(GTest QUIET)
if(NOT GTest_FOUND)
  set(GTEST_SOURCE_DIR "/usr/src/googletest" CACHE PATH "GoogleTest sources, used when no GTest package is found")
  if(NOT EXISTS ${GTEST_SOURCE_DIR}/CMakeLists.txt)
    message(FATAL_ERROR "GoogleTest not found: install it, set GTEST_SOURCE_DIR, or configure with -DBUILD_TESTING=OFF")
  endif()
  set(INSTALL_GTEST OFF CACHE BOOL "" FORCE)
  set(BUILD_GMOCK OFF CACHE BOOL "" FORCE)
  add_subdirectory(${GTEST_SOURCE_DIR} ${CMAKE_BINARY_DIR}/googletest EXCLUDE_FROM_ALL)
endif()

add_executable(culsm_tests
  support.cpp
  test_spring_law.cpp
  test_oscillator.cpp
  test_lattice.cpp
  test_breaking.cpp
  test_determinism.cpp
  test_slot_model.cpp
  test_mixed.cpp
  test_ensemble.cpp
  test_io.cpp
  test_faults.cpp
  test_gpu.cpp
  test_stability.cpp
  test_data_file.cpp
  test_quasistatic.cpp
)
target_link_libraries(culsm_tests PRIVATE culsm_core GTest::gtest_main)
# The GPU tests call the CUDA runtime themselves (e.g. to fill the card before loading a scene).
if(CULSM_HAVE_CUDA)
  target_compile_definitions(culsm_tests PRIVATE CULSM_TEST_CUDA_RUNTIME=1)
endif()
target_compile_options(culsm_tests PRIVATE -Wall -Wextra -Wpedantic -Wshadow)
include(GoogleTest)
gtest_discover_tests(culsm_tests WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR} DISCOVERY_TIMEOUT 60)
