// splatmap: the command-line tool (evaluation, replay of sources, later recording and offline
// runs). Each command family lives in its own file and registers itself on the app.

#include <CLI/CLI.hpp>

#include "service/cli/commands.hpp"

int main(int argc, char** argv) {
  CLI::App app{"splatmap: RGB-D Gaussian Splatting SLAM tools"};
  app.require_subcommand(1);
  app.set_version_flag("--version", SPLATMAP_VERSION);
  int exit_code = 0;
  splatmap::cli::register_eval_commands(app, exit_code);
  splatmap::cli::register_replay_command(app, exit_code);
  splatmap::cli::register_run_command(app, exit_code);
  splatmap::cli::register_record_command(app, exit_code);
  splatmap::cli::register_compact_command(app, exit_code);
  splatmap::cli::register_render_command(app, exit_code);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // Prints help/version (exit 0) or the usage error; every usage error exits 2.
    return app.exit(e) == 0 ? 0 : 2;
  }
  return exit_code;
}
