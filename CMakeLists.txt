cmake_minimum_required(VERSION 3.25)
project(ploss VERSION 0.1.0
  DESCRIPTION "Simplified decision making under uncertainty with online guarantees (PLoss / PbLoss)"
  LANGUAGES CXX)

# Tests, examples, benchmarks and install rules are on only when ploss is the top-level project
# (fmt's convention), so that add_subdirectory(ploss) in another project builds just the library.
option(PLOSS_BUILD_TESTS "Build the test suite" ${PROJECT_IS_TOP_LEVEL})
option(PLOSS_BUILD_EXAMPLES "Build the examples (each is also a test)" ${PROJECT_IS_TOP_LEVEL})
option(PLOSS_BUILD_BENCH "Build the Google Benchmark suite" ${PROJECT_IS_TOP_LEVEL})
option(PLOSS_BUILD_APP "Build the ploss command-line tool" ON)
option(PLOSS_INSTALL "Generate install rules and the CMake package" ${PROJECT_IS_TOP_LEVEL})
option(PLOSS_NATIVE "Optimise for this machine's CPU (-march=native); the default build is portable" OFF)
option(PLOSS_WERROR "Treat warnings as errors" OFF)
option(PLOSS_BUILD_FUZZ "Build the libFuzzer target (clang)" OFF)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Random123 REQUIRED)
find_package(fmt REQUIRED)
find_package(OpenMP REQUIRED COMPONENTS CXX)
find_package(tomlplusplus REQUIRED)
# SIMD with run-time dispatch for the entropy kernel (Debian libhwy-dev >= 1.0.3).
find_package(hwy 1.0 REQUIRED)
# Boost.Math (header-only): the exact Student t quantile of the objective rule's intervals.
find_package(Boost 1.71 REQUIRED)

# Internal headers under src/ (test and benchmark hooks, core/parallel.hpp with <omp.h>): for the
# library, the tests, the benchmarks and the Python module; never installed or exported.
add_library(ploss_internal INTERFACE)
target_include_directories(ploss_internal INTERFACE "${CMAKE_CURRENT_SOURCE_DIR}/src")

# Warnings for the project's own targets only (not exported).
add_library(ploss_warnings INTERFACE)
target_compile_options(ploss_warnings INTERFACE -Wall -Wextra -Wpedantic $<$<BOOL:${PLOSS_WERROR}>:-Werror>)
if(PLOSS_NATIVE)
  target_compile_options(ploss_warnings INTERFACE -march=native)
endif()

# ploss::kGitRevision: `git describe --always --dirty` at build time, not configure time (a
# commit after the configure step is what the binary reports); only the generated definition is
# rewritten, and only when the revision changed (cmake/GitRevision.cmake).
find_package(Git QUIET)
set(_ploss_revision_cpp "${CMAKE_CURRENT_BINARY_DIR}/ploss_git_revision.cpp")
add_custom_target(ploss_git_revision
  COMMAND ${CMAKE_COMMAND} -DGIT_EXECUTABLE=${GIT_EXECUTABLE} -DSOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}
          -DOUT=${_ploss_revision_cpp} -P ${CMAKE_CURRENT_SOURCE_DIR}/cmake/GitRevision.cmake
  BYPRODUCTS ${_ploss_revision_cpp}
  COMMENT "ploss: git revision"
  VERBATIM)
configure_file(include/ploss/core/version.hpp.in "${CMAKE_CURRENT_BINARY_DIR}/include/ploss/core/version.hpp" @ONLY)

add_library(ploss
  ${_ploss_revision_cpp}
  src/belief/gaussian_belief.cpp
  src/bounds/entropy_analytic.cpp
  src/bounds/entropy_local.cpp
  src/bounds/return_bounds.cpp
  src/core/communicator.cpp
  src/core/distributed.cpp
  src/core/execution.cpp
  src/engine/belief_plan.cpp
  src/engine/forest_pass.cpp
  src/experiment/characterization.cpp
  src/experiment/characterization_checkpoint.cpp
  src/experiment/decision_checkpoint.cpp
  src/experiment/checkpoint.cpp
  src/experiment/forest_setup.cpp
  src/config/config.cpp
  src/config/scenario_beacons.cpp
  src/config/scenario_light_dark.cpp
  src/config/scenario_linear_gaussian.cpp
  src/config/scenario_registry.cpp
  src/config/scenario_toy.cpp
  src/config/toml_reader.cpp
  src/experiment/decision.cpp
  src/experiment/decision_stage.cpp
  src/experiment/decision_rules.cpp
  src/experiment/decision_params.cpp
  src/experiment/decision_cost.cpp
  src/experiment/decision_projection.cpp
  src/experiment/decision_paper.cpp
  src/experiment/decision_elimination.cpp
  src/experiment/decision_objective.cpp
  src/experiment/decision_exact.cpp
  src/experiment/planner.cpp
  src/experiment/episode.cpp
  src/problem/problem.cpp
  src/config/scenarios.cpp
  src/belief/particle_belief.cpp
  src/filter/kalman_filter.cpp
  src/filter/particle_filter.cpp
  src/filter/resample.cpp
  src/filter/resample_simd.cpp
  src/loss/loss.cpp
  src/models/beacon_observation.cpp
  src/models/beacon_simd.cpp
  src/models/gaussian_util.cpp
  src/models/light_dark_observation.cpp
  src/models/linear_gaussian_motion.cpp
  src/models/linear_gaussian_observation.cpp
  src/models/priors.cpp
  src/models/toy.cpp
  src/policy/policy.cpp
  src/policy/generate.cpp
  src/reward/gaussian_entropy.cpp
  src/reward/kernel_replicates_simd.cpp
  src/reward/kernel_simd.cpp
  src/reward/particle_entropy.cpp
  src/reward/state_rewards.cpp
  src/rng/normal_simd.cpp
  src/rng/portable_math.cpp
  src/rng/stream.cpp
  src/search/pft.cpp
  src/simplify/simplification.cpp
  src/tree/belief_tree.cpp
)
add_library(ploss::ploss ALIAS ploss)
add_dependencies(ploss ploss_git_revision)
target_compile_features(ploss PUBLIC cxx_std_20)
target_include_directories(ploss PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(ploss
  PUBLIC Eigen3::Eigen Random123::Random123
  PRIVATE fmt::fmt OpenMP::OpenMP_CXX tomlplusplus::tomlplusplus hwy::hwy $<BUILD_INTERFACE:Boost::headers>
          $<BUILD_INTERFACE:ploss_warnings> $<BUILD_INTERFACE:ploss_internal>)
# Highway re-includes each of these files once per SIMD target (foreach_target.h) by its name
# under src/ ("reward/kernel_simd.cpp"); Log comes from hwy/contrib/math (header-only: no
# libhwy_contrib).
set(ploss_simd_sources src/reward/kernel_simd.cpp src/reward/kernel_replicates_simd.cpp src/models/beacon_simd.cpp
  src/rng/normal_simd.cpp src/filter/resample_simd.cpp)
set_source_files_properties(${ploss_simd_sources} PROPERTIES INCLUDE_DIRECTORIES "${CMAKE_CURRENT_SOURCE_DIR}/src")
if(PLOSS_NATIVE)
  # With -march=native, Highway 1.0.3 cannot add the dynamic targets: compile the native one only.
  set_source_files_properties(${ploss_simd_sources} PROPERTIES COMPILE_DEFINITIONS HWY_COMPILE_ONLY_STATIC=1)
endif()
# Random draws must be the same bits everywhere: no fused multiply-add may change a rounding.
# The SIMD normals' factors and the beacon model's batched log-likelihoods: the same bits on every
# SIMD target as the scalar code (beacon_observation.cpp: the scalar log_pdf); the resampler's
# points r + k / M, the same doubles in its SIMD counts as in the scalar walk.
set_source_files_properties(src/rng/portable_math.cpp src/rng/stream.cpp src/rng/normal_simd.cpp
  src/models/beacon_simd.cpp src/models/beacon_observation.cpp src/filter/resample.cpp src/filter/resample_simd.cpp
  PROPERTIES COMPILE_OPTIONS -ffp-contract=off)
set_target_properties(ploss PROPERTIES EXPORT_NAME ploss VERSION ${PROJECT_VERSION})

# Many processes (docs/CLUSTER.md): ploss::mpi, the Communicator over MPI, and `mpirun ploss`.
# On by default when MPI is found (Debian: libopenmpi-dev openmpi-bin); the default follows the
# detection until the option is set by hand. ploss::ploss itself never depends on MPI.
set(MPI_CXX_SKIP_MPICXX ON)  # the C API only (the C++ bindings are deprecated)
find_package(MPI COMPONENTS CXX QUIET)
set(_ploss_mpi_auto ${MPI_CXX_FOUND})
if(CMAKE_CXX_FLAGS MATCHES "-fsanitize")
  set(_ploss_mpi_auto OFF)  # Open MPI's own allocations would fill LeakSanitizer's reports
endif()
if(NOT _ploss_mpi_auto)
  set(_ploss_mpi_auto OFF)
endif()
if(DEFINED CACHE{PLOSS_WITH_MPI} AND DEFINED CACHE{_PLOSS_WITH_MPI_AUTO}
   AND PLOSS_WITH_MPI STREQUAL _PLOSS_WITH_MPI_AUTO AND NOT _PLOSS_WITH_MPI_AUTO STREQUAL _ploss_mpi_auto)
  set(PLOSS_WITH_MPI ${_ploss_mpi_auto} CACHE BOOL "Build ploss::mpi and the MPI-enabled ploss tool" FORCE)
endif()
set(_PLOSS_WITH_MPI_AUTO ${_ploss_mpi_auto} CACHE INTERNAL "PLOSS_WITH_MPI's detected default")
option(PLOSS_WITH_MPI "Build ploss::mpi and the MPI-enabled ploss tool" ${_ploss_mpi_auto})
if(PLOSS_WITH_MPI)
  find_package(MPI COMPONENTS CXX REQUIRED)
  add_library(ploss_mpi src/mpi/mpi_communicator.cpp)
  add_library(ploss::mpi ALIAS ploss_mpi)
  target_link_libraries(ploss_mpi PUBLIC ploss::ploss MPI::MPI_CXX PRIVATE fmt::fmt $<BUILD_INTERFACE:ploss_warnings>)
  set_target_properties(ploss_mpi PROPERTIES EXPORT_NAME mpi VERSION ${PROJECT_VERSION})
else()
  message(STATUS "ploss: MPI is off (no MPI found, or PLOSS_WITH_MPI=OFF); scripts/install-deps installs Open MPI")
endif()

if(PLOSS_BUILD_APP)
  add_subdirectory(apps/ploss)
endif()

# Python bindings (python/, docs/PYTHON.md): built by default when pybind11 and Python 3's
# development files are found (Debian: pybind11-dev, python3-dev), with Debian's interpreter,
# which sees python3-numpy; never by default under sanitizer flags (a plain interpreter cannot
# load an instrumented module). The default follows the detection until the option is set by hand.
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Python interpreter of the bindings")
endif()
set(_ploss_python_auto OFF)
set(_ploss_python_why "pybind11 or Python 3 development files not found (scripts/install-deps installs them)")
if(CMAKE_CXX_FLAGS MATCHES "-fsanitize")
  set(_ploss_python_why "sanitizer flags: a plain interpreter cannot load an instrumented module")
else()
  find_package(Python3 COMPONENTS Interpreter Development QUIET)
  if(Python3_FOUND)
    find_package(pybind11 CONFIG QUIET)
    if(pybind11_FOUND)
      set(_ploss_python_auto ON)
    endif()
  endif()
endif()
if(DEFINED CACHE{PLOSS_BUILD_PYTHON} AND DEFINED CACHE{_PLOSS_BUILD_PYTHON_AUTO}
   AND PLOSS_BUILD_PYTHON STREQUAL _PLOSS_BUILD_PYTHON_AUTO AND NOT _PLOSS_BUILD_PYTHON_AUTO STREQUAL _ploss_python_auto)
  set(PLOSS_BUILD_PYTHON ${_ploss_python_auto} CACHE BOOL "Build the Python bindings (python/)" FORCE)
endif()
set(_PLOSS_BUILD_PYTHON_AUTO ${_ploss_python_auto} CACHE INTERNAL "PLOSS_BUILD_PYTHON's detected default")
option(PLOSS_BUILD_PYTHON "Build the Python bindings (python/)" ${_ploss_python_auto})
if(PLOSS_BUILD_PYTHON)
  find_package(Python3 COMPONENTS Interpreter Development REQUIRED)
  find_package(pybind11 CONFIG REQUIRED)
  add_subdirectory(python)
elseif(NOT _ploss_python_auto)
  message(STATUS "ploss: the Python bindings are off: ${_ploss_python_why}")
endif()

if(PLOSS_BUILD_TESTS OR PLOSS_BUILD_EXAMPLES)
  enable_testing()
endif()
if(PLOSS_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()
if(PLOSS_BUILD_TESTS)
  add_subdirectory(tests)
endif()
if(PLOSS_BUILD_FUZZ)
  add_subdirectory(fuzz)
endif()
if(PLOSS_BUILD_BENCH)
  find_package(benchmark QUIET)
  if(benchmark_FOUND)
    add_subdirectory(bench)
  else()
    message(STATUS "ploss: Google Benchmark not found; benchmarks are off (scripts/install-deps installs it)")
  endif()
endif()

if(PLOSS_INSTALL)
  set(_ploss_installed ploss)
  if(PLOSS_WITH_MPI)
    list(APPEND _ploss_installed ploss_mpi)
  endif()
  install(TARGETS ${_ploss_installed} EXPORT plossTargets
    ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
    LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
    INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
  install(DIRECTORY include/ploss DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} FILES_MATCHING PATTERN "*.hpp")
  install(FILES "${CMAKE_CURRENT_BINARY_DIR}/include/ploss/core/version.hpp"
    DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/ploss/core)
  set(PLOSS_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/ploss)
  install(EXPORT plossTargets NAMESPACE ploss:: DESTINATION ${PLOSS_CMAKE_DIR})
  configure_package_config_file(cmake/plossConfig.cmake.in "${CMAKE_CURRENT_BINARY_DIR}/plossConfig.cmake"
    INSTALL_DESTINATION ${PLOSS_CMAKE_DIR})
  write_basic_package_version_file("${CMAKE_CURRENT_BINARY_DIR}/plossConfigVersion.cmake"
    COMPATIBILITY SameMinorVersion)
  install(FILES "${CMAKE_CURRENT_BINARY_DIR}/plossConfig.cmake" "${CMAKE_CURRENT_BINARY_DIR}/plossConfigVersion.cmake"
    cmake/FindRandom123.cmake DESTINATION ${PLOSS_CMAKE_DIR})
endif()
