// Bus benchmark (issue 5): pose publish latency through the daemon's path (Publisher + DdsBus,
// loopback Cyclone DDS) to a subscriber process, and the time to publish a 200k-Gaussian map.
//   splatmap_bench_bus [--quick] [--json] [--poses N] [--runs N] [--gaussians N]
//                      [--cyclone-config FILE (default deploy/cyclonedds/loopback.xml)]
// A subscriber child is forked before any DDS entity exists. "Frame result" is the moment
// Publisher::pose() is called: the pose's t_s is CLOCK_MONOTONIC then, and the child's listener
// (on_data_available) computes CLOCK_MONOTONIC - t_s (the clock is system-wide). The child
// answers the parent's questions through a pipe.
#include <dds/dds.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iterator>
#include <map>
#include <memory>
#include <mutex>
#include <random>
#include <string>
#include <vector>

#include "service/bus/dds_bus.hpp"
#include "service/bus/dds_convert.hpp"
#include "service/bus/lcm_bus.hpp"
#include "service/daemon/publisher.hpp"
#include "tests/bus/dds_test_support.hpp"

namespace splatmap {
namespace {

constexpr double kPoseTargetP99Ms = 5.0;     ///< issue 5: pose latency p99
constexpr double kMapTargetMs = 200.0;       ///< issue 5: 200k-Gaussian snapshot published
constexpr int kMapTargetGaussians = 200000;  ///< the map size the target is for
constexpr double kReplyTimeoutS = 20.0;      ///< child's wait for poses or a snapshot
constexpr int kPoseQueue = 64;               ///< the daemon's publish.pose_queue default
constexpr double kMapPeriodS = 0.5;          ///< map period of the concurrent run
constexpr int64_t kWarmupPhase = 0;          ///< pose phase (position x) of warm-up poses

struct Options {
  bool json = false;
  int poses = 2000;
  int runs = 7;
  int gaussians = 200000;
  std::string cyclone_config = SPLATMAP_SOURCE_DIR "/deploy/cyclonedds/loopback.xml";
};

double mono_s() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<double>(ts.tv_sec) + static_cast<double>(ts.tv_nsec) * 1e-9;
}

bool write_all(int fd, const void* data, size_t n) {
  const auto* p = static_cast<const char*>(data);
  while (n > 0) {
    const ssize_t w = write(fd, p, n);
    if (w <= 0) return false;
    p += w;
    n -= static_cast<size_t>(w);
  }
  return true;
}

bool read_all(int fd, void* data, size_t n) {
  auto* p = static_cast<char*>(data);
  while (n > 0) {
    const ssize_t r = read(fd, p, n);
    if (r <= 0) return false;
    p += r;
    n -= static_cast<size_t>(r);
  }
  return true;
}

/// A question from the parent: 'l' latencies of phase a (wait up to wait_s for b of them),
/// 's' the completion time of snapshot version a (wait up to wait_s), 'q' quit.
struct Command {
  char op = 'q';
  int64_t a = 0;
  int64_t b = 0;
  double wait_s = kReplyTimeoutS;
};

// ---- the subscriber child --------------------------------------------------------------------

struct ChildState {
  std::mutex mutex;
  std::condition_variable changed;
  std::map<int64_t, std::vector<double>> latency_s;  // phase -> latencies
  std::map<int64_t, double> snapshot_done_s;         // version -> CLOCK_MONOTONIC when assembled
  bus::MapAssembler assembler;
};

template <class T, class Fn>
void take_all(dds_entity_t reader, Fn on_sample) {
  constexpr int kBatch = 16;
  void* samples[kBatch] = {};
  dds_sample_info_t infos[kBatch];
  int32_t n = 0;
  while ((n = dds_take(reader, samples, infos, kBatch, kBatch)) > 0) {
    for (int32_t i = 0; i < n; ++i) {
      if (infos[i].valid_data) on_sample(*static_cast<const T*>(samples[i]));
    }
    dds_return_loan(reader, samples, n);
  }
}

void on_pose(dds_entity_t reader, void* arg) {
  const double now = mono_s();
  auto& s = *static_cast<ChildState*>(arg);
  const std::lock_guard<std::mutex> lock(s.mutex);
  take_all<geometry_msgs_msg_dds__PoseStamped_>(reader, [&](const auto& m) {
    const auto phase = static_cast<int64_t>(std::lround(m.pose.position.x));
    s.latency_s[phase].push_back(now - bus::from_ros_time(m.header.stamp));
  });
  s.changed.notify_all();
}

void on_chunk(dds_entity_t reader, void* arg) {
  auto& s = *static_cast<ChildState*>(arg);
  const std::lock_guard<std::mutex> lock(s.mutex);
  take_all<splatmap_msg_MapSnapshotChunk>(reader, [&](const auto& chunk) {
    auto done = s.assembler.add(chunk);
    if (done && *done) s.snapshot_done_s[(*done)->version] = mono_s();
  });
  s.changed.notify_all();
}

void on_points(dds_entity_t reader, void*) {
  take_all<sensor_msgs_msg_dds__PointCloud2_>(reader, [](const auto&) {});
}

bool add_reader(dds_entity_t participant, const dds_topic_descriptor_t* desc, const char* topic,
                bool latched, dds_on_data_available_fn fn, ChildState& s) {
  const dds_entity_t reader =
      test::create_reader(participant, desc, topic, latched, latched ? 1 : 0);
  if (reader < 0) return false;
  dds_listener_t* listener = dds_create_listener(&s);
  dds_lset_data_available(listener, fn);
  const dds_return_t rc = dds_set_listener(reader, listener);
  dds_delete_listener(listener);
  return rc >= 0;
}

void answer(ChildState& s, const Command& c, int reply_fd) {
  std::unique_lock<std::mutex> lock(s.mutex);
  const auto deadline =
      std::chrono::steady_clock::now() +
      std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::duration<double>(c.wait_s));
  if (c.op == 'l') {
    s.changed.wait_until(lock, deadline, [&] { return std::ssize(s.latency_s[c.a]) >= c.b; });
    const std::vector<double> v = s.latency_s[c.a];
    lock.unlock();
    const auto n = static_cast<int64_t>(v.size());
    write_all(reply_fd, &n, sizeof(n));
    write_all(reply_fd, v.data(), v.size() * sizeof(double));
  } else {
    s.changed.wait_until(lock, deadline, [&] { return s.snapshot_done_s.count(c.a) > 0; });
    const double t = s.snapshot_done_s.count(c.a) > 0 ? s.snapshot_done_s[c.a] : -1.0;
    lock.unlock();
    write_all(reply_fd, &t, sizeof(t));
  }
}

int child_main(uint32_t domain, int cmd_fd, int reply_fd) {
  ChildState s;
  const dds_entity_t participant = dds_create_participant(domain, nullptr, nullptr);
  const bus::DdsConfig topics;
  const bool ok = participant > 0 &&
                  add_reader(participant, &geometry_msgs_msg_dds__PoseStamped__desc,
                             topics.pose_topic.c_str(), false, on_pose, s) &&
                  add_reader(participant, &splatmap_msg_MapSnapshotChunk_desc,
                             topics.snapshot_topic.c_str(), true, on_chunk, s) &&
                  add_reader(participant, &sensor_msgs_msg_dds__PointCloud2__desc,
                             topics.map_points_topic.c_str(), true, on_points, s);
  const char ready = ok ? 'r' : 'x';
  write_all(reply_fd, &ready, 1);
  Command c;
  while (ok && read_all(cmd_fd, &c, sizeof(c)) && c.op != 'q') answer(s, c, reply_fd);
  if (participant > 0) dds_delete(participant);
  return ok ? 0 : 1;
}

// ---- the publishing parent -------------------------------------------------------------------

struct Link {
  int cmd_fd = -1;
  int reply_fd = -1;

  std::vector<double> latencies_ms(int64_t phase, int64_t expected,
                                   double wait_s = kReplyTimeoutS) const {
    const Command c{'l', phase, expected, wait_s};
    int64_t n = 0;
    if (!write_all(cmd_fd, &c, sizeof(c)) || !read_all(reply_fd, &n, sizeof(n))) return {};
    std::vector<double> v(static_cast<size_t>(n));
    if (!read_all(reply_fd, v.data(), v.size() * sizeof(double))) return {};
    for (double& x : v) x *= 1e3;
    return v;
  }
  double snapshot_done_s(int64_t version) const {
    const Command c{'s', version, 0, kReplyTimeoutS};
    double t = -1.0;
    if (!write_all(cmd_fd, &c, sizeof(c)) || !read_all(reply_fd, &t, sizeof(t))) return -1.0;
    return t;
  }
};

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  const auto rank = static_cast<size_t>(std::ceil(p / 100.0 * static_cast<double>(v.size())));
  return v[std::clamp<size_t>(rank, 1, v.size()) - 1];
}

struct Row {
  std::string metric;
  std::vector<double> ms;
  double target_ms;  // <= 0: informational, no target
  bool p99_target;   // the target applies to p99 (else to the median)
  std::string note;
};

void print_row(const Row& r, bool json) {
  const double p50 = percentile(r.ms, 50), p90 = percentile(r.ms, 90), p99 = percentile(r.ms, 99),
               mx = percentile(r.ms, 100);
  const double judged = r.p99_target ? p99 : p50;
  const char* verdict = r.target_ms <= 0 ? "info" : (judged <= r.target_ms ? "PASS" : "FAIL");
  char target[48] = "-";
  if (r.target_ms > 0) {
    std::snprintf(target, sizeof(target), "%s<=%.0f", r.p99_target ? "p99" : "p50", r.target_ms);
  }
  if (json) {
    std::printf(
        "{\"metric\": \"%s\", \"n\": %zu, \"p50_ms\": %.3f, \"p90_ms\": %.3f, "
        "\"p99_ms\": %.3f, \"max_ms\": %.3f, \"target\": \"%s\", \"verdict\": \"%s\", "
        "\"note\": \"%s\"}\n",
        r.metric.c_str(), r.ms.size(), p50, p90, p99, mx, target, verdict, r.note.c_str());
  } else {
    std::printf("%-44s %6zu %9.3f %9.3f %9.3f %9.3f %10s %7s  %s\n", r.metric.c_str(), r.ms.size(),
                p50, p90, p99, mx, target, verdict, r.note.c_str());
  }
  std::fflush(stdout);
}

std::shared_ptr<const GaussianMap> make_map(int n, int sh_degree) {
  auto map = std::make_shared<GaussianMap>(sh_degree);
  map->resize(static_cast<size_t>(n));
  std::mt19937 rng(1);
  std::uniform_real_distribution<float> u(-3.0f, 3.0f);
  for (float& x : map->means()) x = u(rng);
  for (float& x : map->sh_dc()) x = u(rng);
  for (float& x : map->sh_rest()) x = 0.1f * u(rng);
  return map;
}

/// Publishes `n` poses of phase `phase` at `rate_hz` through the publisher (and, with `map`,
/// one map every kMapPeriodS on its map lane).
void publish_poses(Publisher& publisher, int64_t phase, int n, double rate_hz,
                   const std::shared_ptr<const GaussianMap>& map, int64_t& version) {
  const double t0 = mono_s() + 0.05;
  double next_map = t0;
  for (int i = 0; i < n; ++i) {
    const double due = t0 + i / rate_hz;
    const auto ns = static_cast<int64_t>(due * 1e9);
    const timespec ts{static_cast<time_t>(ns / 1000000000), static_cast<long>(ns % 1000000000)};
    clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr);  // pacing, not a sync
    if (map && mono_s() >= next_map) {
      publisher.map(bus::MapMessage{++version, due, map});
      next_map += kMapPeriodS;
    }
    const SE3 T_w_c(Eigen::Quaterniond::Identity(),
                    Eigen::Vector3d(static_cast<double>(phase), 0.0, 0.0));
    publisher.pose(bus::PoseMessage{i, mono_s(), T_w_c, TrackingState::kTracking});
  }
}

/// Publishes warm-up poses until the child has received one (bounded): discovery is done.
bool warm_up(Publisher& publisher, const Link& link) {
  constexpr int kTries = 100;
  constexpr double kWaitS = 0.2;
  for (int i = 0; i < kTries; ++i) {
    int64_t unused = 0;
    publish_poses(publisher, kWarmupPhase, 10, 100.0, nullptr, unused);
    if (!link.latencies_ms(kWarmupPhase, 1, kWaitS).empty()) return true;
  }
  return false;
}

struct MapTimes {
  std::vector<double> publish_ms, assembled_ms;
};

MapTimes dds_map_runs(bus::DdsBus& dds, const Link& link, const Options& o, int sh_degree,
                      int64_t& version) {
  const auto map = make_map(o.gaussians, sh_degree);
  MapTimes t;
  for (int r = -1; r < o.runs; ++r) {  // run -1: untimed warm-up (matches the latched readers)
    const bus::MapMessage m{++version, 0.0, map};
    const double t0 = mono_s();
    if (Status bad = dds.publish_map(m)) std::fprintf(stderr, "%s\n", bad->to_string().c_str());
    const double t1 = mono_s();
    const double done = link.snapshot_done_s(m.version);
    if (r < 0) continue;
    t.publish_ms.push_back((t1 - t0) * 1e3);
    if (done > 0) t.assembled_ms.push_back((done - t0) * 1e3);
  }
  return t;
}

std::vector<double> lcm_map_runs(const Options& o, int sh_degree) {
  const auto log = std::filesystem::temp_directory_path() /
                   ("splatmap_bench_bus_" + std::to_string(getpid()) + ".lcmlog");
  bus::LcmConfig config;
  config.url = "file://" + log.string() + "?mode=w";
  std::vector<double> ms;
  {
    auto lcm = bus::LcmBus::open(config);
    if (!lcm) {
      std::fprintf(stderr, "LcmBus::open: %s\n", lcm.error().to_string().c_str());
      return ms;
    }
    const auto map = make_map(o.gaussians, sh_degree);
    for (int r = 0; r < o.runs; ++r) {
      const double t0 = mono_s();
      if (Status bad = (*lcm)->publish_map({r + 1, 0.0, map})) {
        std::fprintf(stderr, "%s\n", bad->to_string().c_str());
        break;
      }
      ms.push_back((mono_s() - t0) * 1e3);
    }
  }
  std::error_code ec;
  std::filesystem::remove(log, ec);
  return ms;
}

int parent_main(const Options& o, uint32_t domain, const Link& link) {
  bus::DdsConfig config;
  config.domain_id = domain;
  auto dds = bus::DdsBus::open(config);
  if (!dds) {
    std::fprintf(stderr, "DdsBus::open: %s\n", dds.error().to_string().c_str());
    return 1;
  }
  BusSink<bus::DdsBus> sink("dds", **dds);
  Publisher publisher({&sink}, kPoseQueue, {});
  if (!warm_up(publisher, link)) {
    std::fprintf(stderr, "the subscriber never received a pose (discovery failed)\n");
    return 1;
  }
  const std::string k = std::to_string(o.gaussians / 1000) + "k";
  const int slow = std::max(1, o.poses * 3 / 10);  // the 30 Hz run lasts as long as the 100 Hz
  int64_t version = 0;
  std::vector<Row> rows;
  auto pose_row = [&](const std::string& name, int64_t phase, int n, double hz, bool maps) {
    publish_poses(publisher, phase, n, hz, maps ? make_map(o.gaussians, 0) : nullptr, version);
    auto ms = link.latencies_ms(phase, n);
    const std::string note = std::to_string(ms.size()) + "/" + std::to_string(n) + " received";
    print_row(rows.emplace_back(Row{name, std::move(ms), kPoseTargetP99Ms, true, note}), o.json);
  };
  pose_row("pose latency, 100 Hz", 1, o.poses, 100.0, false);
  pose_row("pose latency, 30 Hz", 2, slow, 30.0, false);
  pose_row("pose latency, 100 Hz + " + k + " map / 0.5 s", 3, o.poses, 100.0, true);
  const int64_t maps_sent = publisher.maps_sent();
  publisher.stop();
  std::fprintf(o.json ? stderr : stdout,
               "# Publisher: %lld maps sent on the map lane; %lld poses dropped, %lld errors\n",
               static_cast<long long>(maps_sent), static_cast<long long>(publisher.dropped()),
               static_cast<long long>(publisher.errors()));
  for (int sh : {0, 3}) {
    const std::string tag = " " + k + " sh" + std::to_string(sh);
    const MapTimes t = dds_map_runs(**dds, link, o, sh, version);
    print_row({"DdsBus::publish_map" + tag, t.publish_ms,
               sh == 0 && o.gaussians >= kMapTargetGaussians ? kMapTargetMs : 0, false,
               "serialise + write chunks + PointCloud2"},
              o.json);
    print_row({"DDS snapshot assembled by subscriber" + tag, t.assembled_ms, 0, false,
               "publish start -> child has all chunks"},
              o.json);
    print_row({"LcmBus::publish_map file://" + tag, lcm_map_runs(o, sh), 0, false, "/tmp log"},
              o.json);
  }
  return 0;
}

bool parse_int(const char* s, int& out) {
  char* end = nullptr;
  const long v = std::strtol(s, &end, 10);
  if (end == s || *end != '\0' || v < 1 || v > 10000000) return false;
  out = static_cast<int>(v);
  return true;
}

bool parse_args(int argc, char** argv, Options& o) {
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const bool has_value = i + 1 < argc;
    if (a == "--json") {
      o.json = true;
    } else if (a == "--quick") {
      o.poses = 500;
      o.runs = 5;
    } else if (a == "--poses" && has_value && parse_int(argv[++i], o.poses)) {
    } else if (a == "--runs" && has_value && parse_int(argv[++i], o.runs)) {
    } else if (a == "--gaussians" && has_value && parse_int(argv[++i], o.gaussians)) {
    } else if (a == "--cyclone-config" && has_value) {
      o.cyclone_config = argv[++i];
    } else {
      std::fprintf(stderr,
                   "usage: %s [--quick] [--json] [--poses N] [--runs N] [--gaussians N] "
                   "[--cyclone-config FILE]\n",
                   argv[0]);
      return false;
    }
  }
  return true;
}

}  // namespace
}  // namespace splatmap

int main(int argc, char** argv) {
  using namespace splatmap;
  Options o;
  if (!parse_args(argc, argv, o)) return 2;
  setenv("CYCLONEDDS_URI", ("file://" + o.cyclone_config).c_str(), 1);  // loopback by default
  const auto domain = static_cast<uint32_t>(1 + getpid() % 200);
  int to_child[2], to_parent[2];
  if (pipe(to_child) != 0 || pipe(to_parent) != 0) return 1;
  const pid_t child = fork();  // before any DDS entity exists in this process
  if (child < 0) return 1;
  if (child == 0) {
    close(to_child[1]);
    close(to_parent[0]);
    _exit(child_main(domain, to_child[0], to_parent[1]));
  }
  close(to_child[0]);
  close(to_parent[1]);
  const Link link{to_child[1], to_parent[0]};
  char ready = 0;
  int rc = 1;
  if (read_all(link.reply_fd, &ready, 1) && ready == 'r') {
    if (!o.json) {
      std::printf(
          "# splatmap_bench_bus: loopback Cyclone DDS domain %u, subscriber in a child "
          "process; %d poses per 100 Hz run, %d timed map runs (after 1 warm-up)\n",
          domain, o.poses, o.runs);
      std::printf(
          "# latency = subscriber callback CLOCK_MONOTONIC - stamp taken at "
          "Publisher::pose(); percentiles nearest-rank (p99 of few runs = max)\n");
      std::printf("%-44s %6s %9s %9s %9s %9s %10s %7s  %s\n", "metric", "n", "p50_ms", "p90_ms",
                  "p99_ms", "max_ms", "target", "verdict", "note");
    }
    rc = parent_main(o, domain, link);
  } else {
    std::fprintf(stderr, "the subscriber process could not create its readers\n");
  }
  const Command quit{'q', 0, 0};
  write_all(link.cmd_fd, &quit, sizeof(quit));
  int status = 0;
  waitpid(child, &status, 0);
  return rc;
}
