# The source factory, map seeding and the `splatmap replay` command end to end.
splatmap_add_test(NAME test_service LABEL integration
  SOURCES test_source_factory.cpp test_depth_seeding.cpp test_replay_cli.cpp
  LIBS splatmap_drivers splatmap_io nlohmann_json::nlohmann_json opencv_imgcodecs)
target_compile_definitions(test_service PRIVATE SPLATMAP_CLI="$<TARGET_FILE:splatmap>")
add_dependencies(test_service splatmap)

# The pipeline's YAML configuration file: parsing, printing, deploy/config/slam.yaml.
splatmap_add_test(NAME splatmap_test_config LABEL unit
  SOURCES test_pipeline_config.cpp
  LIBS splatmap_io)
