// splatmap_dds_probe: a separate subscriber process for bus-level tests. It subscribes
// (reliable) to the pose topic and, when asked, to the map snapshot topic (TRANSIENT_LOCAL, so a
// snapshot published before it started arrives), and writes what it received to --out:
//   poses.txt      one line per pose: "<sec>.<nanosec, 9 digits> tx ty tz qx qy qz qw frame_id"
//                  (values with 17 significant digits, so they read back exactly)
//   snapshot.ply   the first completely assembled snapshot (3DGS PLY)
//   snapshot.json  {"version", "total_gaussians", "sh_degree", "frame_id", "t_s"}
// Exit code 0 once it has --poses poses (and a complete snapshot with --snapshot), 1 on timeout,
// 2 on a setup or write error. CYCLONEDDS_URI selects the network, as for the daemon.

#include <dds/dds.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cinttypes>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "service/bus/dds_convert.hpp"
#include "service/io/map_file.hpp"
#include "tests/bus/dds_test_support.hpp"

namespace {

using splatmap::bus::AssembledMap;

struct ProbeOptions {
  int poses = 0;
  bool snapshot = false;
  double timeout_s = 10.0;
  std::filesystem::path out;
  uint32_t domain_id = 0;
  std::string pose_topic = "rt/splatmap/pose";
  std::string snapshot_topic = "splatmap/map_snapshot";
};

std::string pose_line(const geometry_msgs_msg_dds__PoseStamped_& m) {
  const auto& p = m.pose.position;
  const auto& q = m.pose.orientation;
  char buf[512];
  std::snprintf(buf, sizeof(buf),
                "%" PRId32 ".%09" PRIu32 " %.17g %.17g %.17g %.17g %.17g %.17g %.17g %s\n",
                m.header.stamp.sec, m.header.stamp.nanosec, p.x, p.y, p.z, q.x, q.y, q.z, q.w,
                m.header.frame_id != nullptr ? m.header.frame_id : "");
  return buf;
}

// Takes everything available from both readers (a malformed snapshot chunk is reported, skipped).
void take_available(dds_entity_t pose_reader, dds_entity_t snapshot_reader, std::ofstream& poses,
                    int& pose_count, splatmap::bus::MapAssembler& assembler,
                    std::optional<AssembledMap>& snapshot) {
  constexpr int kBatch = 16;
  void* samples[kBatch] = {};
  dds_sample_info_t infos[kBatch];
  int32_t n = 0;
  while (pose_reader > 0 && (n = dds_take(pose_reader, samples, infos, kBatch, kBatch)) > 0) {
    for (int32_t i = 0; i < n; ++i) {
      if (!infos[i].valid_data) continue;
      poses << pose_line(*static_cast<const geometry_msgs_msg_dds__PoseStamped_*>(samples[i]));
      ++pose_count;
    }
    dds_return_loan(pose_reader, samples, n);
  }
  while (snapshot_reader > 0 &&
         (n = dds_take(snapshot_reader, samples, infos, kBatch, kBatch)) > 0) {
    for (int32_t i = 0; i < n; ++i) {
      if (!infos[i].valid_data || snapshot) continue;
      auto r = assembler.add(*static_cast<const splatmap_msg_MapSnapshotChunk*>(samples[i]));
      if (!r) {
        std::fprintf(stderr, "splatmap_dds_probe: %s\n", r.error().to_string().c_str());
      } else if (*r) {
        snapshot = std::move(**r);
      }
    }
    dds_return_loan(snapshot_reader, samples, n);
  }
  poses.flush();
}

int write_snapshot(const std::filesystem::path& out, const AssembledMap& snapshot) {
  if (splatmap::Status bad = splatmap::write_ply_file(out / "snapshot.ply", snapshot.map)) {
    std::fprintf(stderr, "splatmap_dds_probe: %s\n", bad->to_string().c_str());
    return 2;
  }
  nlohmann::json j;
  j["version"] = snapshot.version;
  j["total_gaussians"] = snapshot.map.size();
  j["sh_degree"] = snapshot.map.sh_degree();
  j["frame_id"] = snapshot.frame_id;
  j["t_s"] = snapshot.t_s;
  std::ofstream(out / "snapshot.json") << j.dump(2) << "\n";
  return 0;
}

int run(const ProbeOptions& o) {
  std::error_code ec;
  std::filesystem::create_directories(o.out, ec);
  std::ofstream poses(o.out / "poses.txt");
  if (!poses) {
    std::fprintf(stderr, "splatmap_dds_probe: cannot write %s\n", (o.out / "poses.txt").c_str());
    return 2;
  }
  const dds_entity_t participant = dds_create_participant(o.domain_id, nullptr, nullptr);
  if (participant < 0) {
    std::fprintf(stderr, "splatmap_dds_probe: participant: %s\n", dds_strretcode(participant));
    return 2;
  }
  const dds_entity_t pose_reader =
      o.poses > 0
          ? splatmap::test::create_reader(participant, &geometry_msgs_msg_dds__PoseStamped__desc,
                                          o.pose_topic, false, 0)
          : 0;
  const dds_entity_t snapshot_reader =
      o.snapshot ? splatmap::test::create_reader(participant, &splatmap_msg_MapSnapshotChunk_desc,
                                                 o.snapshot_topic, true, 1)
                 : 0;
  if (pose_reader < 0 || snapshot_reader < 0) {
    std::fprintf(stderr, "splatmap_dds_probe: reader: %s\n",
                 dds_strretcode(pose_reader < 0 ? pose_reader : snapshot_reader));
    dds_delete(participant);
    return 2;
  }
  const dds_entity_t waitset = dds_create_waitset(participant);
  for (dds_entity_t reader : {pose_reader, snapshot_reader}) {
    if (reader > 0) dds_waitset_attach(waitset, dds_create_readcondition(reader, DDS_ANY_STATE), 0);
  }

  int pose_count = 0;
  splatmap::bus::MapAssembler assembler;
  std::optional<AssembledMap> snapshot;
  auto done = [&] { return pose_count >= o.poses && (!o.snapshot || snapshot); };
  const auto deadline =
      std::chrono::steady_clock::now() + std::chrono::duration_cast<std::chrono::nanoseconds>(
                                             std::chrono::duration<double>(o.timeout_s));
  for (;;) {
    take_available(pose_reader, snapshot_reader, poses, pose_count, assembler, snapshot);
    const auto left = deadline - std::chrono::steady_clock::now();
    if (done() || left <= std::chrono::nanoseconds(0)) break;
    dds_waitset_wait(waitset, nullptr, 0,
                     std::chrono::duration_cast<std::chrono::nanoseconds>(left).count());
  }
  dds_delete(participant);

  int rc = 0;
  if (snapshot) rc = write_snapshot(o.out, *snapshot);
  if (rc == 0 && !done()) {
    std::fprintf(stderr, "splatmap_dds_probe: timeout after %.1f s: %d of %d poses, snapshot %s\n",
                 o.timeout_s, pose_count, o.poses, snapshot ? "complete" : "incomplete");
    return 1;
  }
  if (rc == 0) std::printf("splatmap_dds_probe: %d poses received\n", pose_count);
  if (rc == 0 && snapshot) {
    std::printf("splatmap_dds_probe: snapshot version %" PRId64 ", %zu Gaussians\n",
                snapshot->version, snapshot->map.size());
  }
  return rc;
}

}  // namespace

int main(int argc, char** argv) {
  ProbeOptions o;
  CLI::App app{"Subscribes to splatmap's DDS topics and writes what it received to --out"};
  app.add_option("--poses", o.poses, "number of poses to receive")->check(CLI::NonNegativeNumber);
  app.add_flag("--snapshot", o.snapshot, "also receive one complete map snapshot");
  app.add_option("--timeout-s", o.timeout_s, "give up after this many seconds (exit code 1)");
  app.add_option("--out", o.out, "output folder")->required();
  app.add_option("--domain", o.domain_id, "DDS domain id");
  app.add_option("--pose-topic", o.pose_topic, "PoseStamped topic");
  app.add_option("--snapshot-topic", o.snapshot_topic, "MapSnapshotChunk topic");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  return run(o);
}
