# Benchmarks (Google Benchmark); not CTest tests: speed is reported, never asserted.
add_executable(splatmap_bench_sources bench_sources.cpp)
target_include_directories(splatmap_bench_sources PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(splatmap_bench_sources PRIVATE SPLATMAP_DATA_DIR="${SPLATMAP_DATA_DIR}")
target_link_libraries(splatmap_bench_sources PRIVATE
  splatmap_drivers benchmark::benchmark splatmap_build_flags)

# Rasterizer benchmark (plain program printing a table; --json for one object per row).
add_executable(splatmap_bench_raster bench_raster.cpp
  ../support/raster_scenes.cpp ../support/reference_renderer.cpp)
target_include_directories(splatmap_bench_raster PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(splatmap_bench_raster PRIVATE splatmap_core splatmap_runtime splatmap_build_flags)

# Bus benchmark (issue 5): pose latency through Publisher + DdsBus to a forked subscriber over
# loopback Cyclone DDS, and 200k-Gaussian map publication (DDS and an LCM file:// log).
add_executable(splatmap_bench_bus bench_bus.cpp)
target_include_directories(splatmap_bench_bus PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(splatmap_bench_bus PRIVATE SPLATMAP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(splatmap_bench_bus PRIVATE splatmap_daemon splatmap_bus splatmap_build_flags)
