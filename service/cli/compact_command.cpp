// `splatmap compact IN.ply OUT.ply --ratio R [--method M] [--merge M]`: compacts a saved 3DGS map
// offline with the pipeline's compaction (core/compaction/compaction.hpp) and prints what it did.

#include <spdlog/spdlog.h>

#include <chrono>
#include <cmath>
#include <filesystem>

#include "core/compaction/compaction.hpp"
#include "service/cli/commands.hpp"
#include "service/config/pipeline_config_file.hpp"
#include "service/io/map_file.hpp"
#include "service/runtime/thread_pool.hpp"

namespace splatmap::cli {
namespace {

struct CompactOptions {
  std::filesystem::path in, out;
  double ratio = 0.5;
  std::string method = "masc";
  std::string merge = "moments";
  int threads = 2;
};

/// The enum value spelt `name` in a config name table (the YAML spellings), if any.
template <class Table, class E>
bool from_name(const Table& table, const std::string& name, E& out) {
  for (const auto& [value, spelling] : table) {
    if (spelling == name) {
      out = value;
      return true;
    }
  }
  return false;
}

int run_compact(const CompactOptions& o) {
  CompactionConfig config;
  if (!from_name(kCompactionMethodNames, o.method, config.method) ||
      config.method == CompactionMethod::kNone) {
    spdlog::error("--method must be masc, random, opacity or kmeans, got '{}'", o.method);
    return 2;
  }
  if (!from_name(kMergeCovarianceNames, o.merge, config.merge_covariance)) {
    spdlog::error("--merge must be moments or barycenter, got '{}'", o.merge);
    return 2;
  }
  Result<GaussianMap> map = read_ply_file(o.in);
  if (!map) {
    spdlog::error("{}", map.error().to_string());
    return 2;
  }
  const size_t target = static_cast<size_t>(std::floor(o.ratio * static_cast<double>(map->size())));
  const auto t0 = std::chrono::steady_clock::now();
  ThreadPool pool(o.threads);
  CompactionReport report;
  const MapEdit edit = plan_compaction(*map, target, config, pool, &report);
  apply_map_edit(edit, *map);
  const double ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  if (auto e = write_ply_file(o.out, *map)) {
    spdlog::error("{}", e->to_string());
    return 1;
  }
  spdlog::info("{}: {} -> {} Gaussians ({}: {} merged into {}, {} removed) in {:.0f} ms; wrote {}",
               o.in.string(), report.input, report.output, o.method, report.merged_members,
               report.merged_groups, report.removed, ms, o.out.string());
  return 0;
}

}  // namespace

void register_compact_command(CLI::App& app, int& exit_code) {
  auto opts = std::make_shared<CompactOptions>();
  CLI::App* cmd = app.add_subcommand("compact", "Compact a saved 3DGS map (PLY) to a ratio");
  cmd->add_option("in", opts->in, "Input map (PLY)")->required()->check(CLI::ExistingFile);
  cmd->add_option("out", opts->out, "Output map (PLY)")->required();
  cmd->add_option("--ratio", opts->ratio, "Gaussians kept, as a fraction of the input")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  cmd->add_option("--method", opts->method, "masc | random | opacity | kmeans")
      ->capture_default_str();
  cmd->add_option("--merge", opts->merge, "merged covariance: moments | barycenter")
      ->capture_default_str();
  cmd->add_option("--threads", opts->threads, "threads")
      ->check(CLI::Range(1, 64))
      ->capture_default_str();
  cmd->callback([opts, &exit_code] { exit_code = run_compact(*opts); });
}

}  // namespace splatmap::cli
