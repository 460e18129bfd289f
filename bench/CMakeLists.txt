# Google Benchmark suite (built, not run by the tests): ./build/default/bench/ploss_bench
add_executable(ploss_bench bench_core.cpp)
target_link_libraries(ploss_bench PRIVATE ploss::ploss benchmark::benchmark ploss_warnings)
