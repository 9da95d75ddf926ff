# Measurement programs (not tests): their numbers go into README.md and bench/README.md.
add_executable(ngrid_stencil_study stencil_study.cpp)
ngrid_floor_includes(ngrid_stencil_study ${NGRID_ALL_FLOORS} bench tests)
target_link_libraries(ngrid_stencil_study PRIVATE ngrid_engine)
# The synthetic clouds are the tests' own (tests/test_util.hpp).
target_compile_definitions(ngrid_stencil_study PRIVATE NGRID_TEST_DATA="${CMAKE_SOURCE_DIR}/tests")
# Which stencil offsets hold the neighbours (README 'Stencil').
add_executable(ngrid_stencil_offsets stencil_offsets.cpp)
ngrid_floor_includes(ngrid_stencil_offsets ${NGRID_ALL_FLOORS} bench tests)
target_link_libraries(ngrid_stencil_offsets PRIVATE ngrid_engine)
if(NGRID_HAVE_CUDA)
  # The GPU stage timings at large sizes (bench/gpu/README.md).
  add_executable(ngrid_gpu_steps gpu/gpu_steps.cpp)
  ngrid_floor_includes(ngrid_gpu_steps ${NGRID_ALL_FLOORS} bench tests)
  target_link_libraries(ngrid_gpu_steps PRIVATE ngrid_engine)
endif()
# What a fluid, boundary and void cell cost a step: the default cell costs of the slabs weighted by
# work (bench/mpi/README.md).
add_executable(ngrid_layer_costs mpi/layer_costs.cpp)
ngrid_floor_includes(ngrid_layer_costs ${NGRID_ALL_FLOORS} bench tests)
target_link_libraries(ngrid_layer_costs PRIVATE ngrid_engine)
# How compact a warp's 32 cells are for each tile shape a list build could use (bench/race/README.md).
add_executable(ngrid_group_boxes group_boxes.cpp)
ngrid_floor_includes(ngrid_group_boxes ${NGRID_ALL_FLOORS} bench tests)
target_link_libraries(ngrid_group_boxes PRIVATE ngrid_engine)
