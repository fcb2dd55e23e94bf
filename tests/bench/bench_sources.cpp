// Frame rate of the RGB-D sources: the synthetic scene (noise-free and with noise + moving person,
// 1 and 2 render threads) and the TUM reader on fr1/rpy (PNG decode + undistortion).
// Run: build/tests/bench/splatmap_bench_sources --benchmark_repetitions=10
//        --benchmark_report_aggregates_only=true

#include <benchmark/benchmark.h>

#include <filesystem>

#include "drivers/dataset/tum_source.hpp"
#include "drivers/synthetic/synthetic_source.hpp"

namespace splatmap {
namespace {

void BM_SyntheticFrame(benchmark::State& state) {
  SyntheticConfig config;
  config.num_threads = static_cast<int>(state.range(0));
  config.depth_noise = state.range(1) != 0;
  config.moving_object = state.range(1) != 0;
  config.num_frames = 1 << 30;
  SyntheticSource source(config);
  RgbdFrame frame;
  for (auto _ : state) benchmark::DoNotOptimize(source.next(frame));
  state.counters["frames_per_s"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_SyntheticFrame)
    ->ArgNames({"threads", "noise_and_person"})
    ->Args({1, 0})
    ->Args({2, 0})
    ->Args({2, 1})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

void BM_TumFrame(benchmark::State& state) {
  TumConfig config;
  config.path = std::filesystem::path(SPLATMAP_DATA_DIR) / "tum_fr1_rpy_f200-299";
  auto source = TumSource::open(config);
  if (!source) {
    state.SkipWithError(source.error().to_string().c_str());
    return;
  }
  RgbdFrame frame;
  for (auto _ : state) {
    if ((*source)->next(frame).status == ReadStatus::kEnd) {
      state.PauseTiming();
      source = TumSource::open(config);  // rewind
      state.ResumeTiming();
    }
  }
  state.counters["frames_per_s"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_TumFrame)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace splatmap

BENCHMARK_MAIN();
