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
  SOURCES test_lcm_convert.cpp test_dds_convert.cpp
  LIBS splatmap_bus)
add_dependencies(splatmap_test_bus splatmap_test_lcm_ref)
target_include_directories(splatmap_test_bus SYSTEM PRIVATE ${_ref_out})
