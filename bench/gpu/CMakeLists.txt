# GPU benchmark baselines (built only with the CUDA backend).
enable_language(CUDA)
add_executable(culsm_paper_scheme paper_scheme.cu)
target_link_libraries(culsm_paper_scheme PRIVATE culsm_core)
set_target_properties(culsm_paper_scheme PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)

add_executable(culsm_cuda_startup cuda_startup.cu)
set_target_properties(culsm_cuda_startup PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)

add_executable(culsm_step_latency step_latency.cu)
target_link_libraries(culsm_step_latency PRIVATE culsm_core)  # its include path and --fmad=false
set_target_properties(culsm_step_latency PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
