// `splatmap record`: reads any source and writes every delivered frame, losslessly, to an LCM
// log (splatmap_lcm.rgbd_frame_t on SPLATMAP_RGBD), so `--source lcmlog:FILE` replays it bit
// for bit through the bus format. SIGINT/SIGTERM stop the recording and close the log cleanly.

#include <spdlog/spdlog.h>

#include <atomic>
#include <csignal>
#include <filesystem>

#include "service/bus/lcmlog_source.hpp"
#include "service/cli/commands.hpp"
#include "service/cli/source_options.hpp"

namespace splatmap::cli {
namespace {

std::atomic<bool> g_record_stop{false};
extern "C" void request_record_stop(int) { g_record_stop = true; }

struct RecordOptions {
  SourceConfig source;
  std::filesystem::path out_file;
  int64_t max_frames = -1;  // -1 = all
};

int run_record(const RecordOptions& o) {
  auto source = bus::open_any_source(o.source);
  if (!source) {
    spdlog::error("cannot open source: {}", source.error().to_string());
    return 2;
  }
  auto writer = bus::LcmLogWriter::open(o.out_file);
  if (!writer) {
    spdlog::error("{}", writer.error().to_string());
    return 1;
  }
  FrameSource& src = **source;
  g_record_stop = false;
  std::signal(SIGINT, request_record_stop);
  std::signal(SIGTERM, request_record_stop);
  RgbdFrame frame;
  int64_t skipped = 0;
  while ((o.max_frames < 0 || (*writer)->frames_written() < o.max_frames) && !g_record_stop) {
    const ReadResult r = src.next(frame);
    if (r.status == ReadStatus::kEnd) break;
    if (r.status == ReadStatus::kSkipped) {
      spdlog::warn("source frame skipped: {}", r.error->to_string());
      ++skipped;
      continue;
    }
    if (auto err = (*writer)->write(frame)) {
      if (err->code == ErrorCode::kIoError) {
        spdlog::error("{}", err->to_string());
        return 1;
      }
      spdlog::warn("frame {} not recorded: {}", frame.index, err->to_string());
      ++skipped;
    }
  }
  if (auto err = (*writer)->close()) {
    spdlog::error("{}", err->to_string());
    return 1;
  }
  if (g_record_stop) spdlog::warn("stop requested: the log holds what was recorded");
  spdlog::info("recorded {} frames ({} skipped) from {} to {}", (*writer)->frames_written(),
               skipped, src.info().name, o.out_file.string());
  return 0;
}

}  // namespace

void register_record_command(CLI::App& app, int& exit_code) {
  auto opts = std::make_shared<RecordOptions>();
  CLI::App* cmd = app.add_subcommand(
      "record", "Record any source to an LCM log (replay it with --source lcmlog:FILE)");
  add_source_options(*cmd, opts->source);
  cmd->add_option("--out", opts->out_file, "Output LCM log (FILE.lcmlog)")->required();
  cmd->add_option("--max-frames", opts->max_frames, "Stop after this many frames (-1: all)")
      ->capture_default_str();
  cmd->callback([opts, &exit_code] { exit_code = run_record(*opts); });
}

}  // namespace splatmap::cli
