# splatmapd end to end: the built daemon as a child process, its buses (LCM file:// logs,
# Cyclone DDS on loopback with a separate subscriber process), signals, systemd notify, resume.
splatmap_add_test(NAME splatmap_test_splatmapd LABEL integration
  SOURCES test_daemon_cli.cpp test_daemon_signals.cpp test_daemon_bus.cpp
  LIBS splatmap_bus splatmap_io nlohmann_json::nlohmann_json)
target_compile_definitions(splatmap_test_splatmapd PRIVATE
  SPLATMAP_DAEMON="$<TARGET_FILE:splatmapd>"
  SPLATMAP_CLI="$<TARGET_FILE:splatmap>"
  SPLATMAP_DDS_PROBE="$<TARGET_FILE:splatmap_dds_probe>")
add_dependencies(splatmap_test_splatmapd splatmapd splatmap splatmap_dds_probe)

# SIGKILL at 30 random moments, each restarted with --resume (slow: about two minutes).
splatmap_add_test(NAME splatmap_test_crash LABEL slow
  SOURCES test_daemon_crash.cpp
  LIBS splatmap_bus splatmap_io nlohmann_json::nlohmann_json)
target_compile_definitions(splatmap_test_crash PRIVATE SPLATMAP_DAEMON="$<TARGET_FILE:splatmapd>")
add_dependencies(splatmap_test_crash splatmapd)
