# Benchmarks (Google Benchmark); not CTest tests: speed is reported, never asserted.
add_executable(splatmap_bench_sources bench_sources.cpp)
target_include_directories(splatmap_bench_sources PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(splatmap_bench_sources PRIVATE SPLATMAP_DATA_DIR="${SPLATMAP_DATA_DIR}")
target_link_libraries(splatmap_bench_sources PRIVATE
  splatmap_drivers benchmark::benchmark splatmap_build_flags)
