#include "service/daemon/snapshot_store.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <ctime>
#include <nlohmann/json.hpp>
#include <optional>
#include <vector>

#include "service/io/file_io.hpp"
#include "service/io/map_file.hpp"

namespace splatmap {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr std::string_view kFolderPrefix = "snap-";
constexpr std::string_view kTmpSuffix = ".tmp";
constexpr int kSequenceDigits = 6;  // snap-000042; more digits once past 999999
constexpr size_t kMaxSequenceDigits = 18;
constexpr const char* kLatestFile = "latest";
constexpr const char* kLatestTmpPrefix = "latest.tmp.";  // write_file_atomic's temp files
constexpr const char* kMapFile = "map.ply";
constexpr const char* kTrajectoryFile = "trajectory.txt";
constexpr const char* kManifestFile = "manifest.json";
constexpr const char* kManifestFormat = "splatmap-snapshot";
constexpr int kManifestVersion = 1;

Error io_error(const fs::path& path, const std::string& what) {
  return Error{ErrorCode::kIoError, path.string() + ": " + what};
}

/// Any write error as kIoError, keeping its detail (which names the file).
Error as_io_error(const Error& e) { return Error{ErrorCode::kIoError, e.detail}; }

std::string folder_name(int64_t sequence) {
  std::string digits = std::to_string(sequence);
  if (digits.size() < kSequenceDigits) digits.insert(0, kSequenceDigits - digits.size(), '0');
  return std::string(kFolderPrefix) + digits;
}

/// The sequence number of a complete snapshot's folder name ("snap-000042" -> 42).
std::optional<int64_t> sequence_of(std::string_view name) {
  if (!name.starts_with(kFolderPrefix)) return std::nullopt;
  const std::string_view digits = name.substr(kFolderPrefix.size());
  if (digits.empty() || digits.size() > kMaxSequenceDigits ||
      digits.find_first_not_of("0123456789") != std::string_view::npos) {
    return std::nullopt;
  }
  const int64_t sequence = std::stoll(std::string(digits));
  if (folder_name(sequence) != name) return std::nullopt;  // only the names write() gives
  return sequence;
}

struct Listing {
  std::vector<int64_t> complete;    // ascending
  std::vector<fs::path> leftovers;  // "snap-*.tmp" folders and "latest.tmp.*" files of a crash
};

Listing list_snapshots(const fs::path& dir) {
  Listing out;
  std::error_code ec;
  for (const fs::directory_entry& entry : fs::directory_iterator(dir, ec)) {
    const std::string name = entry.path().filename().string();
    const bool is_dir = entry.is_directory(ec);
    if (is_dir && name.starts_with(kFolderPrefix) && name.ends_with(kTmpSuffix)) {
      out.leftovers.push_back(entry.path());
    } else if (!is_dir && name.starts_with(kLatestTmpPrefix)) {
      out.leftovers.push_back(entry.path());
    } else if (const std::optional<int64_t> sequence = sequence_of(name); sequence && is_dir) {
      out.complete.push_back(*sequence);
    }
  }
  std::sort(out.complete.begin(), out.complete.end());
  return out;
}

Status fsync_dir(const fs::path& dir) {
  const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) return io_error(dir, std::string("open: ") + std::strerror(errno));
  const bool ok = ::fsync(fd) == 0;
  const int err = errno;
  ::close(fd);
  if (!ok) return io_error(dir, std::string("fsync: ") + std::strerror(err));
  return std::nullopt;
}

std::string utc_now() {
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  ::gmtime_r(&now, &tm);
  char text[32];
  std::strftime(text, sizeof(text), "%Y-%m-%dT%H:%M:%SZ", &tm);
  return text;
}

std::string manifest_json(const SnapshotManifest& m) {
  const Eigen::Vector3d& t = m.last_T_w_c.translation();
  const Eigen::Quaterniond& q = m.last_T_w_c.rotation();
  const json j = {
      {"format", kManifestFormat},
      {"version", kManifestVersion},
      {"sequence", m.sequence},
      {"map_version", m.map_version},
      {"frame_index", m.frame_index},
      {"t_s", m.t_s},
      {"last_T_w_c", {{"t_xyz", {t.x(), t.y(), t.z()}}, {"q_xyzw", {q.x(), q.y(), q.z(), q.w()}}}},
      {"map_size", m.map_size},
      {"source", m.source},
      {"created_utc", m.created_utc},
      {"files", {{"map", kMapFile}, {"trajectory", kTrajectoryFile}}},
  };
  return j.dump(2, ' ', false, json::error_handler_t::replace) + "\n";
}

Result<SnapshotManifest> parse_manifest(const std::string& text, const fs::path& path) {
  const json j = json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded()) return Error{ErrorCode::kParseError, path.string() + ": not JSON"};
  try {
    if (j.at("format") != kManifestFormat || j.at("version") != kManifestVersion) {
      return Error{ErrorCode::kParseError, path.string() + ": not a version 1 snapshot manifest"};
    }
    SnapshotManifest m;
    m.sequence = j.at("sequence").get<int64_t>();
    m.map_version = j.at("map_version").get<int64_t>();
    m.frame_index = j.at("frame_index").get<int64_t>();
    m.t_s = j.at("t_s").get<double>();
    const auto t = j.at("last_T_w_c").at("t_xyz").get<std::array<double, 3>>();
    const auto q = j.at("last_T_w_c").at("q_xyzw").get<std::array<double, 4>>();
    m.last_T_w_c = SE3(Eigen::Quaterniond(q[3], q[0], q[1], q[2]), {t[0], t[1], t[2]});
    m.map_size = j.at("map_size").get<int64_t>();
    m.source = j.at("source").get<std::string>();
    m.created_utc = j.at("created_utc").get<std::string>();
    return m;
  } catch (const json::exception& e) {
    return Error{ErrorCode::kParseError, path.string() + ": " + e.what()};
  }
}

/// Loads one snapshot folder; any missing, corrupt or inconsistent file is an error.
Result<LoadedSnapshot> load_folder(const fs::path& folder, int64_t sequence) {
  Result<std::string> text = read_file_text(folder / kManifestFile);
  if (!text) return text.error();
  Result<SnapshotManifest> manifest = parse_manifest(*text, folder / kManifestFile);
  if (!manifest) return manifest.error();
  if (manifest->sequence != sequence) {
    return Error{ErrorCode::kParseError, (folder / kManifestFile).string() + ": sequence " +
                                             std::to_string(manifest->sequence) +
                                             " does not match the folder name"};
  }
  Result<GaussianMap> map = read_ply_file(folder / kMapFile);
  if (!map) return map.error();
  if (static_cast<int64_t>(map->size()) != manifest->map_size) {
    return Error{ErrorCode::kParseError, (folder / kMapFile).string() + ": " +
                                             std::to_string(map->size()) + " Gaussians, manifest " +
                                             std::to_string(manifest->map_size)};
  }
  Result<Trajectory> trajectory = read_tum_trajectory_file(folder / kTrajectoryFile);
  if (!trajectory) return trajectory.error();
  return LoadedSnapshot{folder, std::move(manifest).value(), std::move(map).value(),
                        std::move(trajectory).value()};
}

/// Writes the three files into `tmp` and syncs it.
Status write_files(const fs::path& tmp, const GaussianMap& map, const Trajectory& trajectory,
                   const SnapshotManifest& manifest) {
  if (Status s = write_ply_file(tmp / kMapFile, map)) return as_io_error(*s);
  if (Status s = write_tum_trajectory_file(tmp / kTrajectoryFile, trajectory)) {
    return as_io_error(*s);
  }
  if (Status s = write_file_atomic(tmp / kManifestFile, manifest_json(manifest))) {
    return as_io_error(*s);
  }
  return fsync_dir(tmp);
}

}  // namespace

Status SnapshotConfig::validate() const {
  auto bad = [](const std::string& m) { return Error{ErrorCode::kInvalidArgument, m}; };
  if (state_dir.empty()) return bad("snapshots.state_dir must not be empty");
  // <= 0 turns periodic snapshots off; otherwise the main loop's bounds (10 ms .. a day).
  constexpr double kMinPeriodS = 0.01;
  constexpr double kMaxPeriodS = 86400.0;
  if (std::isnan(period_s) ||
      (period_s > 0.0 && (period_s < kMinPeriodS || period_s > kMaxPeriodS))) {
    return bad("snapshots.period_s must be <= 0 (off) or in [0.01, 86400] seconds, got " +
               std::to_string(period_s));
  }
  if (keep < 1) return bad("snapshots.keep must be >= 1, got " + std::to_string(keep));
  return std::nullopt;
}

SnapshotStore::SnapshotStore(const fs::path& state_dir, int keep)
    : dir_(state_dir / "snapshots"), keep_(keep) {
  SPLATMAP_CHECK(keep >= 1, "SnapshotStore: keep must be >= 1");
}

Result<fs::path> SnapshotStore::write(const GaussianMap& map, const Trajectory& trajectory,
                                      SnapshotManifest manifest) {
  if (Status s = map.validate()) return Error{s->code, "snapshot not written: " + s->detail};
  std::error_code ec;
  fs::create_directories(dir_, ec);
  if (ec) return io_error(dir_, ec.message());
  Listing listing = list_snapshots(dir_);
  for (const fs::path& leftover : listing.leftovers) {
    fs::remove_all(leftover, ec);
    if (ec)
      return io_error(leftover, "removing a leftover of an interrupted write: " + ec.message());
  }
  const int64_t highest = listing.complete.empty() ? 0 : listing.complete.back();
  next_sequence_ = std::max(next_sequence_, highest + 1);
  manifest.sequence = next_sequence_;
  manifest.map_size = static_cast<int64_t>(map.size());
  manifest.created_utc = utc_now();

  const std::string name = folder_name(manifest.sequence);
  const fs::path tmp = dir_ / (name + std::string(kTmpSuffix));
  const fs::path final_dir = dir_ / name;
  fs::create_directory(tmp, ec);
  if (ec) return io_error(tmp, ec.message());
  Status status = write_files(tmp, map, trajectory, manifest);
  if (!status) {
    fs::rename(tmp, final_dir, ec);
    status = ec ? Status(io_error(final_dir, "rename: " + ec.message())) : fsync_dir(dir_);
  }
  if (status) {
    fs::remove_all(tmp, ec);
    return *status;
  }
  ++next_sequence_;
  if (Status s = write_file_atomic(dir_ / kLatestFile, name + "\n")) return as_io_error(*s);
  if (Status s = fsync_dir(dir_)) return *s;

  // Older snapshots beyond `keep`: a failure here leaves extra folders that the next write
  // removes, never a bad snapshot, so it does not fail this write.
  listing.complete.push_back(manifest.sequence);
  std::sort(listing.complete.begin(), listing.complete.end());
  const size_t keep = static_cast<size_t>(keep_);
  for (size_t i = 0; i + keep < listing.complete.size(); ++i) {
    fs::remove_all(dir_ / folder_name(listing.complete[i]), ec);
  }
  return final_dir;
}

Result<LoadedSnapshot> SnapshotStore::load_latest() const {
  std::optional<int64_t> named;
  if (Result<std::string> text = read_file_text(dir_ / kLatestFile); text) {
    std::string line = *text;
    while (!line.empty() && std::isspace(static_cast<unsigned char>(line.back()))) line.pop_back();
    named = sequence_of(line);
  }
  std::vector<int64_t> order = list_snapshots(dir_).complete;  // newest first, "latest" before all
  std::reverse(order.begin(), order.end());
  if (named) {
    order.erase(std::remove(order.begin(), order.end(), *named), order.end());
    order.insert(order.begin(), *named);
  }
  std::optional<Error> newest_error;
  for (const int64_t sequence : order) {
    const fs::path folder = dir_ / folder_name(sequence);
    if (!fs::is_directory(folder)) continue;  // "latest" names a folder that is gone
    Result<LoadedSnapshot> loaded = load_folder(folder, sequence);
    if (loaded) return loaded;
    if (!newest_error) newest_error = loaded.error();
  }
  return Error{ErrorCode::kMissingFile,
               dir_.string() + ": no complete snapshot" +
                   (newest_error ? " (newest: " + newest_error->detail + ")" : "")};
}

}  // namespace splatmap
