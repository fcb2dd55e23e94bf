#include "service/cli/commands.hpp"
namespace splatmap::cli {
void register_replay_command(CLI::App&, int&) {}
}
