find_package(GTest REQUIRED)
include(GoogleTest)

add_executable(ngrid_unit_tests
  test_sph_kernels.cpp
  test_sorting.cpp
  test_recall.cpp
  test_comparator.cpp
  test_scene_errors.cpp
  test_simulation.cpp)
target_link_libraries(ngrid_unit_tests PRIVATE ngrid_core GTest::gtest GTest::gtest_main)
gtest_discover_tests(ngrid_unit_tests DISCOVERY_TIMEOUT 60 PROPERTIES ENVIRONMENT "OMP_NUM_THREADS=2")

if(NGRID_HAVE_CUDA)
  add_subdirectory(gpu)
endif()
