#include "service/cli/commands.hpp"
namespace splatmap::cli {
void register_eval_commands(CLI::App&, int&) {}
}
