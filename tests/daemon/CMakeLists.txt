# splatmapd's parts: its configuration file, the snapshot store, systemd notifications.
splatmap_add_test(NAME splatmap_test_daemon LABEL unit
  SOURCES test_daemon_config.cpp test_daemon_config_table.cpp test_snapshot_store.cpp
    test_systemd_notify.cpp test_publisher.cpp test_heap_release.cpp
  LIBS splatmap_daemon nlohmann_json::nlohmann_json)
