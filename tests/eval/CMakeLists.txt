# Synthetic checks of the evaluation math (unit) and reproduction of evo's reference numbers on
# the shared TUM trajectories, in the library and through the CLI (integration).
splatmap_add_test(NAME test_eval LABEL unit
  SOURCES test_association.cpp test_alignment_ate.cpp test_rpe.cpp test_image_metrics.cpp
  LIBS splatmap_core splatmap_io)

splatmap_add_test(NAME test_eval_reference LABEL integration
  SOURCES test_eval_reference.cpp test_eval_cli.cpp
  LIBS splatmap_core splatmap_io nlohmann_json::nlohmann_json)
target_compile_definitions(test_eval_reference PRIVATE SPLATMAP_CLI="$<TARGET_FILE:splatmap>")
add_dependencies(test_eval_reference splatmap)
