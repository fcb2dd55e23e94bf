# The pipeline on the synthetic scene (sync mode, deterministic), the service runner's threads,
# and `splatmap run` end to end.
splatmap_add_test(NAME splatmap_test_pipeline LABEL integration
  SOURCES test_pipeline.cpp test_keyframe_selector.cpp
  LIBS splatmap_core splatmap_drivers splatmap_io splatmap_runtime)
splatmap_add_test(NAME splatmap_test_runner LABEL integration
  SOURCES test_bounded_queue.cpp test_thread_pool.cpp test_slam_runner.cpp test_run_cli.cpp
  LIBS splatmap_runtime splatmap_io nlohmann_json::nlohmann_json)
target_compile_definitions(splatmap_test_runner PRIVATE SPLATMAP_CLI="$<TARGET_FILE:splatmap>")
add_dependencies(splatmap_test_runner splatmap)
# `splatmap run` at the shipped defaults on the default source and the real TUM slice (slow).
splatmap_add_test(NAME splatmap_test_defaults LABEL slow
  SOURCES test_shipped_defaults.cpp
  LIBS splatmap_io nlohmann_json::nlohmann_json)
target_compile_definitions(splatmap_test_defaults PRIVATE SPLATMAP_CLI="$<TARGET_FILE:splatmap>")
add_dependencies(splatmap_test_defaults splatmap)
# Heap allocations per frame (malloc is replaced in this binary; the sanitizers replace it
# themselves, so it is not built with them).
if(NOT SPLATMAP_SANITIZE)
  splatmap_add_test(NAME splatmap_test_allocations LABEL integration
    SOURCES test_allocations.cpp ${PROJECT_SOURCE_DIR}/tests/support/alloc_hook.cpp
    LIBS splatmap_core splatmap_drivers splatmap_runtime splatmap_daemon)
endif()
