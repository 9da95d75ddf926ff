# The CUDA backend: a static library part of the kernels floor (ngrid_kernels links it) when CUDA is found.
add_library(ngrid_cuda STATIC
  device_support.cu
  sort_lines.cu
  gather.cu
  interaction.cu
  wcsph_steps.cu
  mdbc_steps.cu
  uniform_search.cu
  exact_search.cu
  pair_list.cu
  placement.cu
  state_sums.cu
  cuda_backend.cu)
ngrid_floor_includes(ngrid_cuda kernels)
set_target_properties(ngrid_cuda PROPERTIES
  CUDA_STANDARD 17
  CUDA_STANDARD_REQUIRED ON
  CUDA_RUNTIME_LIBRARY Static
  POSITION_INDEPENDENT_CODE ON)
target_link_libraries(ngrid_cuda PUBLIC CUDA::cudart_static)
target_compile_options(ngrid_cuda PRIVATE
  $<$<COMPILE_LANGUAGE:CUDA>:-lineinfo -Xcompiler=-Wall,-Wextra --expt-relaxed-constexpr>)

# Reproducible build: no fused multiply-add, IEEE division and square root, no flush to zero, so
# that the GPU state equals the CPU backend's (compiled with -ffp-contract=off) bit for bit.
# Otherwise nvcc's defaults (fmad on): the fast build.
if(NGRID_REPRODUCIBLE)
  target_compile_options(ngrid_cuda PRIVATE
    $<$<COMPILE_LANGUAGE:CUDA>:-fmad=false -prec-div=true -prec-sqrt=true -ftz=false>)
  target_compile_definitions(ngrid_cuda PRIVATE NGRID_CUDA_REPRODUCIBLE=1)
else()
  # As DualSPHysics builds its GPU code (src/source/Makefile: -use_fast_math): approximate division
  # and square root, FMA contraction, denormals flushed to zero. The fast build is checked against the
  # CPU within tolerances (the FastBuild GPU tests).
  target_compile_options(ngrid_cuda PRIVATE $<$<COMPILE_LANGUAGE:CUDA>:-use_fast_math>)
  target_compile_definitions(ngrid_cuda PRIVATE NGRID_CUDA_REPRODUCIBLE=0)
endif()
