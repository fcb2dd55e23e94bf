# splatmap_io: files on disk (atomic writes, trajectories, maps). Used by the CLI and the daemon.
add_library(splatmap_io STATIC
  config/pipeline_config_file.cpp
  io/file_io.cpp
  io/map_file.cpp
)
target_include_directories(splatmap_io PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(splatmap_io PUBLIC splatmap_core splatmap_drivers
  PRIVATE splatmap_build_flags yaml-cpp)

# splatmap_runtime: the service's threads around the pipeline (CLI runs and the daemon).
add_library(splatmap_runtime STATIC
  runtime/slam_runner.cpp
)
target_include_directories(splatmap_runtime PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(splatmap_runtime PUBLIC splatmap_core splatmap_drivers
  PRIVATE splatmap_build_flags)

# splatmap_bus: message converters, one file per bus (the transports come with the daemon).
add_library(splatmap_bus STATIC
  bus/lcm_convert.cpp
  bus/dds_convert.cpp
)
target_include_directories(splatmap_bus PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(splatmap_bus PUBLIC splatmap_core splatmap_lcm_types splatmap_dds_types
  PRIVATE splatmap_build_flags)

# splatmap: the CLI.
add_executable(splatmap
  cli/main.cpp
  cli/eval_commands.cpp
  cli/replay_command.cpp
  cli/run_command.cpp
  cli/run_report.cpp
  cli/source_options.cpp
)
target_compile_definitions(splatmap PRIVATE SPLATMAP_VERSION="${PROJECT_VERSION}")
target_link_libraries(splatmap PRIVATE
  splatmap_io splatmap_runtime splatmap_drivers opencv_imgcodecs CLI11::CLI11 nlohmann_json::nlohmann_json spdlog::spdlog
  splatmap_build_flags)
install(TARGETS splatmap RUNTIME DESTINATION bin)
