#pragma once
// Command-line options that choose and configure a FrameSource (shared by CLI commands and,
// later, the daemon's --source override).

#include <CLI/CLI.hpp>

#include "drivers/source_factory.hpp"

namespace splatmap::cli {

/// Adds --source and the per-source options, writing into `config`.
void add_source_options(CLI::App& cmd, SourceConfig& config);

}  // namespace splatmap::cli
