# splatmap_io: files on disk (atomic writes, trajectories, maps). Used by the CLI and the daemon.
add_library(splatmap_io STATIC
  config/yaml_fields.cpp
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
  runtime/thread_pool.cpp
)
target_include_directories(splatmap_runtime PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(splatmap_runtime PUBLIC splatmap_core splatmap_drivers
  PRIVATE splatmap_build_flags)

# splatmap_bus: message converters, one file per bus (the transports come with the daemon).
add_library(splatmap_bus STATIC
  bus/lcm_convert.cpp
  bus/lcm_map_convert.cpp
  bus/lcm_bus.cpp
  bus/lcmlog_source.cpp
  bus/dds_convert.cpp
  bus/dds_snapshot_convert.cpp
  bus/dds_bus.cpp
  bus/mask_inbox.cpp
)
target_include_directories(splatmap_bus PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(splatmap_bus PUBLIC splatmap_core splatmap_drivers splatmap_lcm_types
  splatmap_dds_types PRIVATE splatmap_build_flags)

# splatmap_daemon: splatmapd's parts (snapshots, systemd, publishing, the service loop).
add_library(splatmap_daemon STATIC
  config/daemon_config_file.cpp
  daemon/daemon_config.cpp
  daemon/snapshot_store.cpp
  daemon/systemd_notify.cpp
  daemon/publisher.cpp
  daemon/daemon.cpp
  daemon/daemon_tasks.cpp
)
target_include_directories(splatmap_daemon PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(splatmap_daemon PUBLIC splatmap_io splatmap_runtime splatmap_bus
  PRIVATE splatmap_build_flags PkgConfig::SYSTEMD spdlog::spdlog nlohmann_json::nlohmann_json yaml-cpp)

# splatmapd: the daemon.
add_executable(splatmapd daemon/main.cpp)
target_compile_definitions(splatmapd PRIVATE SPLATMAP_VERSION="${PROJECT_VERSION}")
target_link_libraries(splatmapd PRIVATE splatmap_daemon CLI11::CLI11 spdlog::spdlog splatmap_build_flags)
install(TARGETS splatmapd RUNTIME DESTINATION bin)

# splatmap: the CLI.
add_executable(splatmap
  cli/main.cpp
  cli/eval_commands.cpp
  cli/replay_command.cpp
  cli/run_command.cpp
  cli/run_log.cpp
  cli/record_command.cpp
  cli/compact_command.cpp
  cli/render_command.cpp
  cli/run_plot.cpp
  cli/run_report.cpp
  cli/source_options.cpp
)
target_compile_definitions(splatmap PRIVATE SPLATMAP_VERSION="${PROJECT_VERSION}")
target_link_libraries(splatmap PRIVATE
  splatmap_io splatmap_runtime splatmap_bus splatmap_drivers opencv_imgcodecs CLI11::CLI11 nlohmann_json::nlohmann_json spdlog::spdlog
  splatmap_build_flags)
install(TARGETS splatmap RUNTIME DESTINATION bin)
