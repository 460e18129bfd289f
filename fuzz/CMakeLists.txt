# libFuzzer target over the config parser and --set overrides (clang only; preset "fuzz").
add_executable(ploss_fuzz_config fuzz_config.cpp)
target_link_libraries(ploss_fuzz_config PRIVATE ploss::ploss)
target_link_options(ploss_fuzz_config PRIVATE -fsanitize=fuzzer)

# libFuzzer target over the checkpoint reader (frame and payload), and the program that writes
# its seed corpus from real checkpoints (run by scripts/test before fuzzing).
add_executable(ploss_fuzz_checkpoint fuzz_checkpoint.cpp)
target_link_libraries(ploss_fuzz_checkpoint PRIVATE ploss::ploss)
target_link_options(ploss_fuzz_checkpoint PRIVATE -fsanitize=fuzzer)
add_executable(ploss_fuzz_checkpoint_seeds checkpoint_seeds.cpp)
target_link_libraries(ploss_fuzz_checkpoint_seeds PRIVATE ploss::ploss)

# The same over the decision checkpoint (ploss decide --resume): its reader and the resumed
# decision, seeded from real checkpoints of every rule.
add_executable(ploss_fuzz_decision_checkpoint fuzz_decision_checkpoint.cpp)
target_link_libraries(ploss_fuzz_decision_checkpoint PRIVATE ploss::ploss)
target_link_options(ploss_fuzz_decision_checkpoint PRIVATE -fsanitize=fuzzer)
add_executable(ploss_fuzz_decision_checkpoint_seeds decision_checkpoint_seeds.cpp)
target_link_libraries(ploss_fuzz_decision_checkpoint_seeds PRIVATE ploss::ploss)
# Their candidates come from the decision tests' fixtures (tests/support/decision_fixtures.hpp).
target_include_directories(ploss_fuzz_decision_checkpoint PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_include_directories(ploss_fuzz_decision_checkpoint_seeds PRIVATE ${PROJECT_SOURCE_DIR}/tests)

# The same over `ploss episode`'s finished runs (the payload --resume reads), seeded from real
# runs.
add_executable(ploss_fuzz_episode_runs fuzz_episode_runs.cpp)
target_link_libraries(ploss_fuzz_episode_runs PRIVATE ploss::ploss)
target_link_options(ploss_fuzz_episode_runs PRIVATE -fsanitize=fuzzer)
add_executable(ploss_fuzz_episode_runs_seeds episode_runs_seeds.cpp)
target_link_libraries(ploss_fuzz_episode_runs_seeds PRIVATE ploss::ploss)
target_include_directories(ploss_fuzz_episode_runs PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_include_directories(ploss_fuzz_episode_runs_seeds PRIVATE ${PROJECT_SOURCE_DIR}/tests)
