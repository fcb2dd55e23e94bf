#pragma once
// Registration of the CLI's command families. Each sets `exit_code` when its callback runs
// (0 success, 1 runtime failure, 2 bad arguments or input files).

#include <CLI/CLI.hpp>

namespace splatmap::cli {

void register_eval_commands(CLI::App& app, int& exit_code);    // eval ate|rpe|image
void register_replay_command(CLI::App& app, int& exit_code);   // replay --source SRC --out DIR
void register_run_command(CLI::App& app, int& exit_code);      // run --source SRC --out DIR
void register_record_command(CLI::App& app, int& exit_code);   // record --source SRC --out FILE
void register_compact_command(CLI::App& app, int& exit_code);  // compact IN.ply OUT.ply --ratio R
void register_render_command(CLI::App& app, int& exit_code);   // render --map M --trajectory T

}  // namespace splatmap::cli
