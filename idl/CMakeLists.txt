# Bus message definitions, compiled at build time (no hand-written code here):
#  - LCM (`lcm/*.lcm`) by lcm-gen into header-only C++: target splatmap_lcm_types;
#  - DDS IDL (`dds/*.idl`) by idlc_generate into C: target splatmap_dds_types, final
#    (XCDR1), case-sensitive, and NO_TYPE_INFO (a Cyclone 11 peer crashed a 0.10.2 publisher during
#    XTypes type lookup; see ../shared/ECOSYSTEM.md).
# The daemon's converters (one file per bus) include these; the bus itself is issue 5.
find_program(SPLATMAP_LCM_GEN lcm-gen REQUIRED)
find_program(SPLATMAP_IDLC idlc REQUIRED)

set(_lcm_sources lcm/pose_t.lcm lcm/status_t.lcm lcm/map_chunk_t.lcm lcm/rgbd_frame_t.lcm)
set(_lcm_out ${CMAKE_CURRENT_BINARY_DIR}/lcm)
set(_lcm_headers)
foreach(_src ${_lcm_sources})
  get_filename_component(_name ${_src} NAME_WE)
  set(_header ${_lcm_out}/splatmap_lcm/${_name}.hpp)
  add_custom_command(OUTPUT ${_header}
    COMMAND ${SPLATMAP_LCM_GEN} --cpp --cpp-hpath ${_lcm_out} ${CMAKE_CURRENT_SOURCE_DIR}/${_src}
    DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${_src}
    COMMENT "lcm-gen ${_src}")
  list(APPEND _lcm_headers ${_header})
endforeach()
add_custom_target(splatmap_lcm_gen DEPENDS ${_lcm_headers})
add_library(splatmap_lcm_types INTERFACE)
add_dependencies(splatmap_lcm_types splatmap_lcm_gen)
# SYSTEM: generated code is not held to the project warnings (it shadows a field named pos).
target_include_directories(splatmap_lcm_types SYSTEM INTERFACE ${_lcm_out})
target_link_libraries(splatmap_lcm_types INTERFACE PkgConfig::LCM)

idlc_generate(TARGET splatmap_dds_types
  FILES dds/ros_pose.idl dds/ros_tf.idl dds/ros_point_cloud.idl dds/ros_image.idl
    dds/splatmap_msgs.idl
  FEATURES case-sensitive
  DEFAULT_EXTENSIBILITY final
  NO_TYPE_INFO)
target_link_libraries(splatmap_dds_types INTERFACE CycloneDDS::ddsc)
