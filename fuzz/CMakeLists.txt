# libFuzzer target over the config parser and --set overrides (clang only; preset "fuzz").
add_executable(ploss_fuzz_config fuzz_config.cpp)
target_link_libraries(ploss_fuzz_config PRIVATE ploss::ploss)
target_link_options(ploss_fuzz_config PRIVATE -fsanitize=fuzzer)
