# splatmapd end to end: the built daemon as a child process, its command line, signals, systemd
# notify, snapshots and resume (needs only the daemon: CI also runs it under ASan + UBSan in the
# fuzz tree, deploy/sanitize.sh unit).
splatmap_add_test(NAME splatmap_test_splatmapd LABEL integration
  SOURCES test_daemon_cli.cpp test_daemon_signals.cpp
  LIBS splatmap_bus splatmap_io nlohmann_json::nlohmann_json)
target_compile_definitions(splatmap_test_splatmapd PRIVATE SPLATMAP_DAEMON="$<TARGET_FILE:splatmapd>")
add_dependencies(splatmap_test_splatmapd splatmapd)

# Its buses: LCM file:// logs (recorded with the CLI) and Cyclone DDS on loopback with a separate
# subscriber process.
splatmap_add_test(NAME splatmap_test_daemon_bus LABEL integration
  SOURCES test_daemon_bus.cpp
  LIBS splatmap_bus splatmap_io nlohmann_json::nlohmann_json)
target_compile_definitions(splatmap_test_daemon_bus PRIVATE
  SPLATMAP_DAEMON="$<TARGET_FILE:splatmapd>"
  SPLATMAP_CLI="$<TARGET_FILE:splatmap>"
  SPLATMAP_DDS_PROBE="$<TARGET_FILE:splatmap_dds_probe>")
add_dependencies(splatmap_test_daemon_bus splatmapd splatmap splatmap_dds_probe)

# SIGKILL at 30 random moments, each restarted with --resume (slow: about two minutes).
splatmap_add_test(NAME splatmap_test_crash LABEL slow
  SOURCES test_daemon_crash.cpp
  LIBS splatmap_bus splatmap_io nlohmann_json::nlohmann_json)
target_compile_definitions(splatmap_test_crash PRIVATE SPLATMAP_DAEMON="$<TARGET_FILE:splatmapd>")
add_dependencies(splatmap_test_crash splatmapd)
