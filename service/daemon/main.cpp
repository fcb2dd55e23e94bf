// splatmapd: the SLAM daemon. See README ("Running the daemon") and deploy/config/splatmapd.yaml.
//   splatmapd [--config FILE] [--source SPEC] [--resume] [--log-level L]
//   splatmapd --print-config | --check-config | --version

#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/sinks/systemd_sink.h>
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <optional>
#include <string>

#include "service/config/daemon_config_file.hpp"
#include "service/daemon/daemon.hpp"
#include "service/daemon/daemon_state.hpp"

namespace {

constexpr int kExitUsage = 64;  // EX_USAGE: unknown flag or missing value

struct Flags {
  std::string config_path;
  std::string source;
  std::string log_level;
  bool resume = false;
  bool print_config = false;
  bool check_config = false;
};

/// journald under systemd (JOURNAL_STREAM is set) or when asked; the console otherwise.
void set_up_logging(const splatmap::LoggingConfig& logging) {
  const bool journald = logging.sink == "journald" ||
                        (logging.sink == "auto" && std::getenv("JOURNAL_STREAM") != nullptr);
  std::shared_ptr<spdlog::logger> logger;
  if (journald) {
    logger = std::make_shared<spdlog::logger>(
        "splatmapd", std::make_shared<spdlog::sinks::systemd_sink_mt>("splatmapd"));
    logger->set_pattern("%v");
  } else {
    logger = spdlog::stderr_color_mt("splatmapd");
    logger->set_pattern("[%Y-%m-%d %H:%M:%S.%e] [%^%l%$] %v");
  }
  spdlog::set_default_logger(logger);
  spdlog::set_level(spdlog::level::from_str(logging.level));
  spdlog::flush_on(spdlog::level::info);
}

/// The config file (or the defaults) with the command-line overrides, validated.
splatmap::Result<splatmap::DaemonConfig> load_config(const Flags& flags) {
  splatmap::DaemonConfig config;
  if (!flags.config_path.empty()) {
    auto loaded = splatmap::load_daemon_config_file(flags.config_path);
    if (!loaded) return loaded.error();
    config = std::move(loaded).value();
  }
  if (!flags.source.empty()) config.source.spec = flags.source;
  if (!flags.log_level.empty()) config.logging.level = flags.log_level;
  if (auto err = config.validate()) return *err;
  return config;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"splatmapd: RGB-D Gaussian Splatting SLAM daemon"};
  Flags flags;
  app.add_option("--config", flags.config_path, "YAML config (deploy/config/splatmapd.yaml)");
  app.add_option("--source", flags.source,
                 "overrides source.spec: synthetic, tum:PATH, replica:PATH, lcmlog:FILE");
  app.add_option("--log-level", flags.log_level,
                 "overrides logging.level: trace, debug, info, warn, error");
  app.add_flag("--resume", flags.resume, "start from the latest snapshot in the state directory");
  app.add_flag("--print-config", flags.print_config, "print the effective config and exit");
  app.add_flag("--check-config", flags.check_config, "validate the config and exit");
  app.set_version_flag("--version", std::string("splatmapd ") + SPLATMAP_VERSION);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : kExitUsage;
  }
  const auto config = load_config(flags);
  if (!config) {
    std::fprintf(stderr, "splatmapd: bad config: %s\n", config.error().detail.c_str());
    return splatmap::kExitConfig;
  }
  if (flags.print_config) {
    std::cout << splatmap::format_daemon_config(*config);
    return 0;
  }
  if (flags.check_config) {
    std::printf("splatmapd: config OK\n");
    return 0;
  }
  set_up_logging(config->logging);
  splatmap::configure_heap();
  splatmap::block_daemon_signals();  // before any thread starts
  splatmap::Daemon daemon(*config, {flags.config_path, flags.resume, flags.log_level});
  return daemon.run();
}
