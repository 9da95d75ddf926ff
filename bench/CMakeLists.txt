# Measurement programs (not tests): their numbers go into README.md and bench/README.md.
add_executable(ngrid_stencil_study stencil_study.cpp)
target_link_libraries(ngrid_stencil_study PRIVATE ngrid_core)
# The synthetic clouds are the tests' own (tests/test_util.hpp).
target_compile_definitions(ngrid_stencil_study PRIVATE NGRID_TEST_DATA="${CMAKE_SOURCE_DIR}/tests")
# Which stencil offsets hold the neighbours (README 'Stencil').
add_executable(ngrid_stencil_offsets stencil_offsets.cpp)
target_link_libraries(ngrid_stencil_offsets PRIVATE ngrid_core)
