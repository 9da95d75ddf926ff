# Measurement programs (not tests): their numbers go into README.md and bench/README.md.
add_executable(ngrid_stencil_study stencil_study.cpp)
target_link_libraries(ngrid_stencil_study PRIVATE ngrid_core)
