find_package(GTest REQUIRED)
include(GoogleTest)

# One GoogleTest executable per module; every TEST becomes its own ctest entry.
function(ploss_add_test name)
  add_executable(${name} ${ARGN})
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(${name} PRIVATE ploss::ploss ploss_internal GTest::gtest_main GTest::gmock OpenMP::OpenMP_CXX fmt::fmt
                                        ploss_warnings)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 TEST_PREFIX "${name}.")
endfunction()

ploss_add_test(test_core core/test_distributed.cpp)
ploss_add_test(test_rng rng/test_stream.cpp rng/test_portable_math.cpp)
target_link_libraries(test_rng PRIVATE hwy::hwy)  # SetSupportedTargetsForTest: normals on every SIMD target
ploss_add_test(test_models models/test_models.cpp models/test_batched.cpp models/test_light_dark.cpp)
ploss_add_test(test_belief belief/test_belief.cpp)
ploss_add_test(test_filter filter/test_resample.cpp filter/test_particle_filter.cpp filter/test_kalman.cpp)
target_link_libraries(test_filter PRIVATE hwy::hwy)  # SetSupportedTargetsForTest: the resampler's counts on every target
ploss_add_test(test_reward reward/test_particle_entropy.cpp reward/test_rewards.cpp reward/test_weighted_reward.cpp)
ploss_add_test(test_loss loss/test_loss.cpp)
ploss_add_test(test_bounds bounds/test_entropy_analytic.cpp bounds/test_entropy_local.cpp)

# The include rule of docs/ARCHITECTURE.md: no module includes a higher layer.
find_package(Python3 COMPONENTS Interpreter QUIET)
if(Python3_Interpreter_FOUND)
  add_test(NAME layers.includes COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/scripts/check-layers ${PROJECT_SOURCE_DIR})
endif()

# A downstream project finds the installed package with find_package(ploss).
add_test(NAME package.find_package
  COMMAND ${CMAKE_COMMAND}
    -DPLOSS_BUILD_DIR=${PROJECT_BINARY_DIR}
    -DDOWNSTREAM_SOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/package/downstream
    -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/package_work
    -DGENERATOR=${CMAKE_GENERATOR}
    -P ${CMAKE_CURRENT_SOURCE_DIR}/package/run_find_package.cmake)
set_tests_properties(package.find_package PROPERTIES TIMEOUT 300)
# A world from outside: a scenario kind and a command on ploss::cli, built against the installed
# package, run end to end.
if(PLOSS_BUILD_APP)
  add_test(NAME package.downstream_world
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/package/run_world.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR} ${CMAKE_GENERATOR})
  set_tests_properties(package.downstream_world PROPERTIES TIMEOUT 300)
endif()
ploss_add_test(test_policy policy/test_policy.cpp)
ploss_add_test(test_tree tree/test_tree.cpp)
ploss_add_test(test_simplify simplify/test_simplify.cpp)
ploss_add_test(test_engine engine/test_forest_pass.cpp)
ploss_add_test(test_search search/test_pft.cpp)
ploss_add_test(test_experiment experiment/test_characterization.cpp experiment/test_decision.cpp
               experiment/test_decision_race.cpp experiment/test_decision_objective.cpp
               experiment/test_decision_exact.cpp experiment/test_checkpoint.cpp
               experiment/test_decision_checkpoint.cpp experiment/test_decision_stage.cpp
               experiment/test_decision_rules.cpp experiment/test_planner.cpp)
target_compile_definitions(test_experiment PRIVATE PLOSS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
ploss_add_test(test_episode experiment/test_episode.cpp)
ploss_add_test(test_config config/test_config.cpp config/test_scenario_keys.cpp config/test_light_dark.cpp)
target_compile_definitions(test_config PRIVATE PLOSS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
ploss_add_test(test_added_kind config/test_added_kind.cpp)

# End-to-end: the command line against the interface contract, and the plotting script.
if(PLOSS_BUILD_APP)
  add_test(NAME cli.end_to_end COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_cli.sh $<TARGET_FILE:ploss_cli> ${PROJECT_SOURCE_DIR})
  set_tests_properties(cli.end_to_end PROPERTIES TIMEOUT 600)
  add_test(NAME cli.checkpoint_damage
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_checkpoint_damage.sh $<TARGET_FILE:ploss_cli> ${PROJECT_SOURCE_DIR})
  set_tests_properties(cli.checkpoint_damage PROPERTIES TIMEOUT 600)
  add_test(NAME cli.decide_resume
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_decide_resume.sh $<TARGET_FILE:ploss_cli> ${PROJECT_SOURCE_DIR})
  set_tests_properties(cli.decide_resume PROPERTIES TIMEOUT 600)
  add_test(NAME cli.plan COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_plan.sh $<TARGET_FILE:ploss_cli> ${PROJECT_SOURCE_DIR})
  set_tests_properties(cli.plan PROPERTIES TIMEOUT 300)
  add_test(NAME cli.episode COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_episode.sh $<TARGET_FILE:ploss_cli> ${PROJECT_SOURCE_DIR})
  set_tests_properties(cli.episode PROPERTIES TIMEOUT 300)
endif()
add_test(NAME plot.script COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/plot/test_plot.sh)
set_tests_properties(plot.script PROPERTIES TIMEOUT 300 SKIP_RETURN_CODE 77)

# The Python bindings (python/, docs/PYTHON.md): pytest over tests/python with the package from
# this build tree (tests/python/conftest.py turns "no tests collected" into a failure).
if(TARGET ploss_python)
  add_test(NAME python.pytest
    COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider tests/python
    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(python.pytest PROPERTIES TIMEOUT 600 LABELS python
    ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python;PLOSS_BIN_DIR=${PROJECT_BINARY_DIR}/bin;PYTHONDONTWRITEBYTECODE=1;MPLBACKEND=Agg")
endif()
# Every bad input of docs/ROBUSTNESS.md: exit 2, the expected message, no directory left behind.
if(PLOSS_BUILD_APP)
  add_test(NAME cli.bad_inputs COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/bad_inputs/run.sh $<TARGET_FILE:ploss_cli>)
endif()

# Over MPI (docs/CLUSTER.md): mpirun -np 2 / 3 against the single process, interrupts, a killed
# rank, --resume with another number of ranks.
if(PLOSS_BUILD_APP AND PLOSS_WITH_MPI)
  add_test(NAME mpi.end_to_end
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/mpi/test_mpi.sh $<TARGET_FILE:ploss_cli> ${PROJECT_SOURCE_DIR} ${MPIEXEC_EXECUTABLE})
  # RUN_SERIAL: its interrupt checks time signals against a run of a few seconds.
  set_tests_properties(mpi.end_to_end PROPERTIES TIMEOUT 900 LABELS mpi RUN_SERIAL TRUE)
  # `ploss episode` over 2 and 3 ranks against one process, an interrupt on rank 0, --resume (seconds).
  add_test(NAME mpi.episode
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/mpi/test_mpi_episode.sh $<TARGET_FILE:ploss_cli> ${PROJECT_SOURCE_DIR} ${MPIEXEC_EXECUTABLE})
  set_tests_properties(mpi.episode PROPERTIES TIMEOUT 300 LABELS mpi)
endif()

# `pip install .` (pyproject.toml, python/pep517/ploss_backend.py) into a temporary venv, offline,
# reusing this build tree; then `import ploss` from elsewhere (docs/PYTHON.md).
if(TARGET ploss_python)
  add_test(NAME python.pip_install
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/python/test_pip_install.sh ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR}
            ${Python3_EXECUTABLE})
  # RESOURCE_LOCK: it runs `cmake --build` in this build tree, as docs.commands does.
  set_tests_properties(python.pip_install PROPERTIES TIMEOUT 300 LABELS python RESOURCE_LOCK ploss_build_tree)
endif()

# The shell blocks of README.md and docs/*.md marked `<!-- runnable -->`, at small sizes
# (tests/docs/run_doc_commands.py); and the runner itself fails on a failing block.
if(PLOSS_BUILD_APP)
  set(_ploss_docs_args --repo ${PROJECT_SOURCE_DIR} --build ${PROJECT_BINARY_DIR})
  if(NOT TARGET ploss_python)
    list(APPEND _ploss_docs_args --no-python)
  endif()
  if(PLOSS_WITH_MPI AND MPIEXEC_EXECUTABLE)
    list(APPEND _ploss_docs_args --mpiexec ${MPIEXEC_EXECUTABLE})
  else()
    list(APPEND _ploss_docs_args --no-mpi)
  endif()
  set(_ploss_docs_python /usr/bin/python3)
  if(Python3_EXECUTABLE)
    set(_ploss_docs_python ${Python3_EXECUTABLE})
  endif()
  add_test(NAME docs.commands COMMAND ${_ploss_docs_python} ${CMAKE_CURRENT_SOURCE_DIR}/docs/run_doc_commands.py
                                      ${_ploss_docs_args})
  set_tests_properties(docs.commands PROPERTIES TIMEOUT 900 RESOURCE_LOCK ploss_build_tree)
  add_test(NAME docs.commands_detect_failure
    COMMAND ${_ploss_docs_python} ${CMAKE_CURRENT_SOURCE_DIR}/docs/run_doc_commands.py ${_ploss_docs_args}
            ${CMAKE_CURRENT_SOURCE_DIR}/docs/broken.md)
  set_tests_properties(docs.commands_detect_failure PROPERTIES TIMEOUT 120
    PASS_REGULAR_EXPRESSION "does_not_exist.toml: cannot open the config file.*differ.*2 blocks run, 2 failed")
endif()
