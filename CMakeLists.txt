cmake_minimum_required(VERSION 3.25)
project(ngrid VERSION 0.1.0 LANGUAGES C CXX)

include(CheckLanguage)
include(FeatureSummary)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(NGRID_CUDA AUTO CACHE STRING "CUDA backend: AUTO, ON or OFF")
set(NGRID_NCCL AUTO CACHE STRING "NCCL halo transport (needs CUDA): AUTO, ON or OFF")
set(NGRID_VTK AUTO CACHE STRING "VTK library, used by tests to read back the VTK XML snapshots: AUTO, ON or OFF")
option(NGRID_REPRODUCIBLE "GPU: -fmad=false, IEEE division and square root, so the GPU equals the CPU bit for bit" OFF)
option(NGRID_TESTS "Build the GoogleTest suite" ON)
set_property(CACHE NGRID_CUDA PROPERTY STRINGS AUTO ON OFF)
set_property(CACHE NGRID_NCCL PROPERTY STRINGS AUTO ON OFF)
set_property(CACHE NGRID_VTK PROPERTY STRINGS AUTO ON OFF)

# The CPU never contracts a*b+c into an FMA: the results are then the same on every backend and rank count.
add_compile_options($<$<COMPILE_LANGUAGE:CXX>:-ffp-contract=off>)

find_package(OpenMP REQUIRED COMPONENTS CXX)
find_package(MPI REQUIRED COMPONENTS C CXX)
find_package(tomlplusplus REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json REQUIRED)
set(HDF5_PREFER_PARALLEL ON)
find_package(HDF5 COMPONENTS C)
set_package_properties(OpenMP PROPERTIES TYPE REQUIRED PURPOSE "CPU backend threads")
set_package_properties(MPI PROPERTIES TYPE REQUIRED PURPOSE "slabs over ranks")
set_package_properties(tomlplusplus PROPERTIES TYPE REQUIRED PURPOSE "scene files")
set_package_properties(CLI11 PROPERTIES TYPE REQUIRED PURPOSE "command line")
set_package_properties(nlohmann_json PROPERTIES TYPE REQUIRED PURPOSE "summary.json and bench JSON")
set_package_properties(HDF5 PROPERTIES TYPE RECOMMENDED PURPOSE "parallel HDF5 snapshots and checkpoints")

# ---- CUDA ----
set(NGRID_HAVE_CUDA OFF)
if(NOT NGRID_CUDA STREQUAL "OFF")
  if(NOT DEFINED CMAKE_CUDA_COMPILER AND EXISTS /usr/local/cuda/bin/nvcc)
    set(CMAKE_CUDA_COMPILER /usr/local/cuda/bin/nvcc)
  endif()
  check_language(CUDA)
  if(CMAKE_CUDA_COMPILER)
    if(NOT DEFINED CMAKE_CUDA_ARCHITECTURES)
      set(CMAKE_CUDA_ARCHITECTURES 90)
    endif()
    enable_language(CUDA)
    find_package(CUDAToolkit REQUIRED)
    set(NGRID_HAVE_CUDA ON)
  elseif(NGRID_CUDA STREQUAL "ON")
    message(FATAL_ERROR "NGRID_CUDA=ON but no CUDA compiler was found")
  endif()
endif()
# Why an optional part is off, for the configure summary at the end (ngrid_summary_line).
if(NGRID_HAVE_CUDA)
  set(NGRID_CUDA_WHY "nvcc ${CMAKE_CUDA_COMPILER_VERSION}, sm_${CMAKE_CUDA_ARCHITECTURES}")
elseif(NGRID_CUDA STREQUAL "OFF")
  set(NGRID_CUDA_WHY "NGRID_CUDA=OFF, kept in this build folder's cache; -DNGRID_CUDA=AUTO detects nvcc again")
else()
  set(NGRID_CUDA_WHY "no CUDA compiler found (nvcc neither on PATH nor in /usr/local/cuda/bin): CPU backend only")
endif()
add_feature_info(CUDA NGRID_HAVE_CUDA "GPU backend (${NGRID_CUDA_WHY})")

set(NGRID_HAVE_NCCL OFF)
if(NGRID_HAVE_CUDA AND NOT NGRID_NCCL STREQUAL "OFF")
  find_path(NCCL_INCLUDE_DIR nccl.h HINTS ${CUDAToolkit_INCLUDE_DIRS} /usr/include)
  find_library(NCCL_LIBRARY nccl HINTS ${CUDAToolkit_LIBRARY_DIR} /usr/lib/x86_64-linux-gnu)
  if(NCCL_INCLUDE_DIR AND NCCL_LIBRARY)
    set(NGRID_HAVE_NCCL ON)
  elseif(NGRID_NCCL STREQUAL "ON")
    message(FATAL_ERROR "NGRID_NCCL=ON but nccl.h / libnccl were not found")
  endif()
endif()
if(NGRID_HAVE_NCCL)
  set(NGRID_NCCL_WHY "${NCCL_LIBRARY}")
elseif(NOT NGRID_HAVE_CUDA)
  set(NGRID_NCCL_WHY "needs the CUDA backend, which is off")
elseif(NGRID_NCCL STREQUAL "OFF")
  set(NGRID_NCCL_WHY "NGRID_NCCL=OFF was asked for")
else()
  set(NGRID_NCCL_WHY "nccl.h / libnccl not found")
endif()
add_feature_info(NCCL NGRID_HAVE_NCCL "NCCL halo transport on device buffers (${NGRID_NCCL_WHY})")

set(NGRID_HAVE_HDF5 OFF)
if(HDF5_FOUND AND HDF5_IS_PARALLEL)
  set(NGRID_HAVE_HDF5 ON)
endif()
if(NGRID_HAVE_HDF5)
  set(NGRID_HDF5_WHY "parallel HDF5 ${HDF5_VERSION}")
elseif(HDF5_FOUND)
  set(NGRID_HDF5_WHY "HDF5 ${HDF5_VERSION} found but serial; parallel HDF5 (libhdf5-openmpi-dev) is needed: no HDF5 snapshots, no checkpoints")
else()
  set(NGRID_HDF5_WHY "no HDF5 found (libhdf5-openmpi-dev): no HDF5 snapshots, no checkpoints")
endif()
add_feature_info(ParallelHDF5 NGRID_HAVE_HDF5 "HDF5 + XDMF snapshots and checkpoints (${NGRID_HDF5_WHY})")

set(NGRID_HAVE_VTK OFF)
if(NOT NGRID_VTK STREQUAL "OFF")
  find_package(VTK COMPONENTS IOXML QUIET)
  if(VTK_FOUND)
    set(NGRID_HAVE_VTK ON)
  elseif(NGRID_VTK STREQUAL "ON")
    message(FATAL_ERROR "NGRID_VTK=ON but VTK (IOXML) was not found")
  endif()
endif()
if(NGRID_HAVE_VTK AND NGRID_TESTS)
  set(NGRID_VTK_WHY "VTK ${VTK_VERSION}: ngrid_io_vtk_tests is built")
elseif(NOT NGRID_TESTS)
  set(NGRID_VTK_WHY "NGRID_TESTS=OFF: no tests are built")
elseif(NGRID_VTK STREQUAL "OFF")
  set(NGRID_VTK_WHY "NGRID_VTK=OFF was asked for: ngrid_io_vtk_tests is not built")
else()
  set(NGRID_VTK_WHY "VTK (IOXML) not found: ngrid_io_vtk_tests is not built. Debian's libvtk9-dev provides it but conflicts with python3-paraview; the paraview_outputs test checks the files with ParaView's readers instead")
endif()
# Named VTKReadBackTests, not VTK: named VTK, like the package searched QUIET above, the feature was
# left out of CMake's feature summary altogether (CMake 3.25), so the summary hid that it was off.
add_feature_info(VTKReadBackTests NGRID_HAVE_VTK "tests read the snapshots back with VTK's own XML reader (${NGRID_VTK_WHY})")
add_feature_info(Reproducible NGRID_REPRODUCIBLE "GPU state equals the CPU's bit for bit")

# ---- version and provenance ----
execute_process(COMMAND git rev-parse --short=12 HEAD WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}
                OUTPUT_VARIABLE NGRID_GIT_COMMIT OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
execute_process(COMMAND git status --porcelain --untracked-files=no WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}
                OUTPUT_VARIABLE NGRID_GIT_DIRTY OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
if(NOT NGRID_GIT_COMMIT)
  set(NGRID_GIT_COMMIT "unknown")
elseif(NGRID_GIT_DIRTY)
  set(NGRID_GIT_COMMIT "${NGRID_GIT_COMMIT}-dirty")
endif()
# A copy of the tree whose git metadata is not its own (the card's: bench/race/stamp_commit.sh writes
# the commit beside it) names its commit here; it replaces what git says.
set(NGRID_COMMIT "" CACHE STRING "the commit provenance records, where the tree's git metadata is not its own")
if(NGRID_COMMIT)
  set(NGRID_GIT_COMMIT "${NGRID_COMMIT}")
endif()
foreach(f NGRID_HAVE_CUDA NGRID_HAVE_NCCL NGRID_HAVE_HDF5 NGRID_REPRODUCIBLE)
  if(${f})
    set(${f}_BOOL true)
  else()
    set(${f}_BOOL false)
  endif()
endforeach()
if(NGRID_REPRODUCIBLE)
  set(NGRID_CUDA_EXTRA_FLAGS "-fmad=false -prec-div=true -prec-sqrt=true")
else()
  set(NGRID_CUDA_EXTRA_FLAGS "-fmad=true")
endif()
configure_file(io/build_info.cpp.in ${CMAKE_BINARY_DIR}/generated/build_info.cpp @ONLY)

# ---- the floors: kernels/ below mpi/ below io/ below src/ ----
# Each floor is a library that links only the floors beneath it, and compiles against an include
# root (build/floors/<target>) holding links to those floors alone, so that an include that climbs
# ("src/..." from mpi/, say) is not found and does not build. tests/layering.sh checks the same
# rule by grep, for includes written with a relative path.
function(ngrid_floor_includes target)
  set(root ${CMAKE_BINARY_DIR}/floors/${target})
  file(MAKE_DIRECTORY ${root})
  foreach(folder ${ARGN})
    file(CREATE_LINK ${CMAKE_SOURCE_DIR}/${folder} ${root}/${folder} SYMBOLIC)
  endforeach()
  target_include_directories(${target} PRIVATE ${root})
endfunction()
set(NGRID_ALL_FLOORS kernels mpi io src)
find_package(Threads REQUIRED)

add_library(ngrid_kernels STATIC
  kernels/stencil.cpp
  kernels/sph_params.cpp
  kernels/cpu_ngrid.cpp
  kernels/cpu_exact.cpp
  kernels/cpu_pair_list.cpp
  kernels/cpu_uniform.cpp
  kernels/cpu_backend.cpp
  kernels/backends.cpp)
ngrid_floor_includes(ngrid_kernels kernels)
target_link_libraries(ngrid_kernels PUBLIC OpenMP::OpenMP_CXX)
target_compile_definitions(ngrid_kernels PUBLIC NGRID_HAVE_CUDA=$<BOOL:${NGRID_HAVE_CUDA}>
                                                NGRID_HAVE_NCCL=$<BOOL:${NGRID_HAVE_NCCL}>
                                                NGRID_HAVE_HDF5=$<BOOL:${NGRID_HAVE_HDF5}>)
if(NGRID_HAVE_CUDA)
  add_subdirectory(kernels/cuda)
  target_link_libraries(ngrid_kernels PUBLIC ngrid_cuda)
endif()

add_library(ngrid_mpi STATIC
  mpi/comm.cpp
  mpi/collective.cpp
  mpi/halo_depth.cpp
  mpi/slab_decomposition.cpp
  mpi/slab_transfer.cpp
  mpi/mpi_transport.cpp
  mpi/halo_exchange.cpp
  mpi/cross_rank_sort.cpp)
ngrid_floor_includes(ngrid_mpi kernels mpi)
target_link_libraries(ngrid_mpi PUBLIC ngrid_kernels MPI::MPI_CXX)
if(NGRID_HAVE_NCCL)
  # The NCCL halo transport (mpi/transport.hpp says what it does and why a run does not use it yet).
  target_sources(ngrid_mpi PRIVATE mpi/nccl_transport.cpp)
  target_include_directories(ngrid_mpi PRIVATE ${NCCL_INCLUDE_DIR})
  target_link_libraries(ngrid_mpi PUBLIC ${NCCL_LIBRARY} CUDA::cudart_static)
endif()

add_library(ngrid_io STATIC
  io/atomic_file.cpp
  io/output_dir.cpp
  io/series.cpp
  io/vtk_writer.cpp
  io/async_writer.cpp
  ${CMAKE_BINARY_DIR}/generated/build_info.cpp)
ngrid_floor_includes(ngrid_io kernels mpi io)
target_link_libraries(ngrid_io PUBLIC ngrid_mpi Threads::Threads)
if(NGRID_HAVE_HDF5)
  target_sources(ngrid_io PRIVATE io/hdf5_util.cpp io/hdf5_writer.cpp io/checkpoint.cpp io/checkpoint_attributes.cpp)
  target_link_libraries(ngrid_io PRIVATE HDF5::HDF5)
else()
  target_sources(ngrid_io PRIVATE io/hdf5_stubs.cpp)
endif()

add_library(ngrid_engine STATIC
  src/scene.cpp
  src/scene_tables.cpp
  src/scene_choices.cpp
  src/scene_text.cpp
  src/search_choice.cpp
  src/setup.cpp
  src/boundary_ghosts.cpp
  src/grid_layout.cpp
  src/void_cells.cpp
  src/recall.cpp
  src/relayout.cpp
  src/ngrid_solver.cpp
  src/uniform_solver.cpp
  src/simulation.cpp
  src/work_window.cpp
  src/time_step.cpp
  src/step_policy.cpp
  src/diagnostics.cpp
  src/summary.cpp
  src/progress.cpp
  src/run_output.cpp
  src/run_checkpoints.cpp
  src/run_probes.cpp
  src/signals.cpp
  src/run_command.cpp
  src/bench_command.cpp)
ngrid_floor_includes(ngrid_engine ${NGRID_ALL_FLOORS})
target_link_libraries(ngrid_engine PUBLIC ngrid_io tomlplusplus::tomlplusplus CLI11::CLI11 nlohmann_json::nlohmann_json)
foreach(t ngrid_kernels ngrid_mpi ngrid_io ngrid_engine)
  target_compile_options(${t} PRIVATE -Wall -Wextra)
endforeach()

add_executable(ngrid src/main.cpp)
ngrid_floor_includes(ngrid ${NGRID_ALL_FLOORS})
target_link_libraries(ngrid PRIVATE ngrid_engine)
add_subdirectory(bench)

if(NGRID_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

feature_summary(WHAT ALL FATAL_ON_MISSING_REQUIRED_PACKAGES)

# ---- the configure summary in plain words: what is built, and for each optional part that is
# off, why (the same reasons as above, without CMake's package lists) ----
find_program(NGRID_PVPYTHON pvpython)
if(NGRID_PVPYTHON)
  set(NGRID_PARAVIEW_WHY "pvpython at ${NGRID_PVPYTHON}: paraview_outputs opens the outputs with ParaView's readers")
else()
  set(NGRID_PARAVIEW_WHY "pvpython not found (apt-get install python3-paraview, about 440 MB; .ci/run installs it): paraview_outputs is reported as skipped")
endif()
function(ngrid_summary_line what on why)
  if(${on})
    set(state "on ")
  else()
    set(state "OFF")
  endif()
  string(LENGTH "${what}" len)
  math(EXPR pad "26 - ${len}")
  if(pad LESS 1)
    set(pad 1)
  endif()
  string(REPEAT " " ${pad} spaces)
  message(STATUS "  ${what}${spaces}${state}  ${why}")
endfunction()
set(NGRID_ON ON)
message(STATUS "ngrid ${PROJECT_VERSION} (${NGRID_GIT_COMMIT}), ${CMAKE_BUILD_TYPE} build in ${CMAKE_BINARY_DIR}:")
ngrid_summary_line("CPU backend (OpenMP)" NGRID_ON "OpenMP ${OpenMP_CXX_VERSION}")
ngrid_summary_line("MPI ranks" NGRID_ON "MPI ${MPI_CXX_VERSION} (${MPIEXEC_EXECUTABLE})")
ngrid_summary_line("GPU backend (CUDA)" NGRID_HAVE_CUDA "${NGRID_CUDA_WHY}")
ngrid_summary_line("NCCL halo transport" NGRID_HAVE_NCCL "${NGRID_NCCL_WHY}")
ngrid_summary_line("Parallel HDF5" NGRID_HAVE_HDF5 "${NGRID_HDF5_WHY}")
if(NGRID_TESTS)
  set(NGRID_VTK_TESTS_ON ${NGRID_HAVE_VTK})
else()
  set(NGRID_VTK_TESTS_ON OFF)
endif()
ngrid_summary_line("Tests" NGRID_TESTS "NGRID_TESTS=${NGRID_TESTS}")
ngrid_summary_line("VTK read-back tests" NGRID_VTK_TESTS_ON "${NGRID_VTK_WHY}")
if(NGRID_TESTS)
  ngrid_summary_line("ParaView test (pvpython)" NGRID_PVPYTHON "${NGRID_PARAVIEW_WHY}")
endif()
