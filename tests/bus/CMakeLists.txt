# Bus converters over the real transports (LCM memq://). The reference bot_core type is
# generated here, for tests only.
set(_ref_out ${CMAKE_CURRENT_BINARY_DIR}/lcm_ref)
add_custom_command(OUTPUT ${_ref_out}/bot_core/pose_t.hpp
  COMMAND ${SPLATMAP_LCM_GEN} --cpp --cpp-hpath ${_ref_out}
          ${CMAKE_CURRENT_SOURCE_DIR}/bot_core_pose_t.lcm
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bot_core_pose_t.lcm
  COMMENT "lcm-gen bot_core_pose_t.lcm (test reference)")
add_custom_target(splatmap_test_lcm_ref DEPENDS ${_ref_out}/bot_core/pose_t.hpp)

splatmap_add_test(NAME splatmap_test_bus LABEL bus
  SOURCES test_lcm_convert.cpp test_dds_convert.cpp test_mask_inbox.cpp
  LIBS splatmap_bus)
add_dependencies(splatmap_test_bus splatmap_test_lcm_ref)
target_include_directories(splatmap_test_bus SYSTEM PRIVATE ${_ref_out})

# splatmap_dds_probe: a separate DDS subscriber process for bus-level tests (built with the
# tests, not installed). It uses the test helpers in dds_test_support.hpp, not gtest.
add_executable(splatmap_dds_probe dds_probe.cpp)
target_link_libraries(splatmap_dds_probe PRIVATE splatmap_bus splatmap_io CLI11::CLI11
  nlohmann_json::nlohmann_json splatmap_build_flags)

# DdsBus over loopback Cyclone DDS, and the probe as a child process.
splatmap_add_test(NAME splatmap_test_dds_bus LABEL bus
  SOURCES test_dds_snapshot_convert.cpp test_dds_bus_stream.cpp test_dds_bus_map.cpp
          test_dds_probe.cpp
  LIBS splatmap_bus splatmap_io nlohmann_json::nlohmann_json)
add_dependencies(splatmap_test_dds_bus splatmap_dds_probe)
target_compile_definitions(splatmap_test_dds_bus PRIVATE
  SPLATMAP_DDS_PROBE="$<TARGET_FILE:splatmap_dds_probe>")
