# CuLSM engine: one executable, a CPU (OpenMP) backend always, a CUDA backend when available.
set(CULSM_CUDA "AUTO" CACHE STRING "Build the CUDA backend: AUTO (when a CUDA compiler is found), ON, OFF")
set_property(CACHE CULSM_CUDA PROPERTY STRINGS AUTO ON OFF)
option(CULSM_NATIVE "Optimise for the build machine's CPU (-march=native)" ON)
set(CULSM_SANITIZE "" CACHE STRING "Sanitizers for tests, e.g. address,undefined")
option(CULSM_FUZZ "Coverage instrumentation for the libFuzzer targets of tests/fuzz (clang)" OFF)
set(CMAKE_CUDA_ARCHITECTURES 90 CACHE STRING "CUDA architectures (90: H100/H200)")

find_package(OpenMP REQUIRED COMPONENTS CXX)

set(culsm_use_cuda OFF)
if(CULSM_CUDA STREQUAL "ON" OR CULSM_CUDA STREQUAL "AUTO")
  include(CheckLanguage)
  check_language(CUDA)
  if(CMAKE_CUDA_COMPILER)
    enable_language(CUDA)
    set(culsm_use_cuda ON)
  elseif(CULSM_CUDA STREQUAL "ON")
    message(FATAL_ERROR "CULSM_CUDA=ON but no CUDA compiler was found (set CMAKE_CUDA_COMPILER)")
  endif()
endif()
message(STATUS "CuLSM CUDA backend: ${culsm_use_cuda}")
set(CULSM_HAVE_CUDA ${culsm_use_cuda} PARENT_SCOPE)

set(culsm_version_header ${CMAKE_CURRENT_BINARY_DIR}/generated/version.hpp)
add_custom_target(culsm_version
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR} -DOUTPUT=${culsm_version_header}
          -DPROJECT_VERSION=${PROJECT_VERSION} -P ${CMAKE_CURRENT_SOURCE_DIR}/cmake/version.cmake
  BYPRODUCTS ${culsm_version_header}
  COMMENT "culsm version stamp")

add_library(culsm_core STATIC
  src/app/commands.cpp
  src/app/progress.cpp
  src/app/quasistatic.cpp
  src/app/dump_pipeline.cpp
  src/app/ensemble.cpp
  src/app/group_run.cpp
  src/app/run.cpp
  src/backend/backend.cpp
  src/backend/cpu_backend.cpp
  src/backend/device_arrays.cpp
  src/io/atomic_file.cpp
  src/io/data_file.cpp
  src/io/dump.cpp
  src/io/restart.cpp
  src/io/thermo.cpp
  src/io/tokens.cpp
  src/model/create_bonds.cpp
  src/model/host_memory.cpp
  src/model/stability.cpp
  src/model/topology.cpp
)
if(culsm_use_cuda)
  target_sources(culsm_core PRIVATE src/backend/cuda/cuda_backend.cu)
  set_target_properties(culsm_core PROPERTIES CUDA_SEPARABLE_COMPILATION OFF)
  find_package(CUDAToolkit REQUIRED)
  target_link_libraries(culsm_core PUBLIC CUDA::cudart_static)
else()
  target_sources(culsm_core PRIVATE src/backend/cuda_unavailable.cpp)
endif()
target_include_directories(culsm_core PUBLIC src ${CMAKE_CURRENT_BINARY_DIR}/generated)
add_dependencies(culsm_core culsm_version)
target_compile_features(culsm_core PUBLIC cxx_std_17)
target_link_libraries(culsm_core PUBLIC OpenMP::OpenMP_CXX)

set(culsm_warnings -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor)
if(CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  list(APPEND culsm_warnings -Wno-pass-failed)  # simd/unroll pragmas are hints (sanitizer builds drop them)
endif()
# sqrt must not set errno and float conversions need not preserve FP-exception flags: otherwise
# they count as side effects and the spring loop does not vectorise. Neither changes a result
# (IEEE rounding stays; no -ffast-math).
# No contraction of a * b + c into fused multiply-adds (GCC contracts by default even in ISO C++,
# nvcc with --fmad=true): where the compiler fuses depends on the code path and on vectorisation,
# so it would make the CPU and GPU backends, and the fused and two-pass steps, differ in the
# last bit. With it off they give the same bits (tests: Determinism.*, Gpu.*).
target_compile_options(culsm_core PUBLIC $<$<COMPILE_LANGUAGE:CXX>:-fno-math-errno -fno-trapping-math -ffp-contract=off>
                                         $<$<COMPILE_LANGUAGE:CUDA>:--fmad=false>)
target_compile_options(culsm_core PRIVATE $<$<COMPILE_LANGUAGE:CXX>:${culsm_warnings}>
                                          $<$<COMPILE_LANGUAGE:CUDA>:-Xcompiler=-Wall,-Wextra,-Wno-unknown-pragmas>)
if(CULSM_NATIVE)
  include(CheckCXXCompilerFlag)
  check_cxx_compiler_flag(-march=native culsm_has_march_native)
  if(culsm_has_march_native)
    target_compile_options(culsm_core PUBLIC $<$<COMPILE_LANGUAGE:CXX>:-march=native -mprefer-vector-width=512>)
  endif()
endif()
if(CULSM_FUZZ)
  target_compile_options(culsm_core PUBLIC -fsanitize=fuzzer-no-link)
endif()
if(CULSM_SANITIZE)
  target_compile_options(culsm_core PUBLIC $<$<COMPILE_LANGUAGE:CXX>:-fsanitize=${CULSM_SANITIZE} -fno-omit-frame-pointer>)
  target_link_options(culsm_core PUBLIC -fsanitize=${CULSM_SANITIZE})
endif()

add_executable(culsm src/app/main.cpp)
target_link_libraries(culsm PRIVATE culsm_core)
target_compile_options(culsm PRIVATE ${culsm_warnings})
set_target_properties(culsm PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
