# GPU tests: label gpu, run on a machine with a CUDA device (`ctest -L gpu`); CI only builds them.
# Without a device they fail rather than skip.
add_executable(ngrid_gpu_tests
  test_gpu_sort.cpp
  test_gpu_step.cpp
  test_gpu_wcsph.cpp
  test_gpu_comparator.cpp
  test_gpu_exact.cpp
  test_gpu_errors.cpp
  test_gpu_relayout.cpp
  test_gpu_symplectic.cpp
  test_gpu_mdbc.cpp)
ngrid_floor_includes(ngrid_gpu_tests ${NGRID_ALL_FLOORS} tests)
target_link_libraries(ngrid_gpu_tests PRIVATE ngrid_engine GTest::gtest GTest::gtest_main)
target_compile_definitions(ngrid_gpu_tests PRIVATE NGRID_TEST_SCENES="${PROJECT_SOURCE_DIR}/scenes")
# Discovery lists the tests after the build (listing needs no device), so that ctest runs them
# where CMake's own modules are absent, as on the GPU machine.
gtest_discover_tests(ngrid_gpu_tests DISCOVERY_TIMEOUT 120
                     PROPERTIES LABELS gpu ENVIRONMENT "OMP_NUM_THREADS=8" TIMEOUT 600)
