// Rasterizer benchmark (issue 3): forward, backward and forward+backward times on room-like
// scenes, median of repeated runs, plus the double reference renderer's time on the same scene.
//   splatmap_bench_raster [--quick] [--json] [--runs N] [--reference-rows-stride N]
// The reference is O(pixels x Gaussians): it renders every N-th pixel row (its pixel subset) and
// its time is scaled up linearly to the full image. Each row runs with both pixel-loop kernels
// (raster::TileKernel: portable, and avx2 where the CPU has it); `vs_portable` is the portable
// kernel's total time over the row's, measured in the same run.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "core/raster/rasterizer.hpp"
#include "service/runtime/thread_pool.hpp"
#include "tests/support/raster_scenes.hpp"
#include "tests/support/reference_renderer.hpp"

namespace splatmap {
namespace {

constexpr int kWarmupRuns = 2;    ///< untimed runs before measuring
constexpr int kDefaultRuns = 10;  ///< timed runs per configuration (median reported)
constexpr int kQuickRuns = 5;
constexpr int kDefaultRowStride = 16;  ///< reference renders every N-th row
constexpr uint32_t kSceneSeed = 1;

struct Options {
  bool quick = false;
  bool json = false;
  int runs = kDefaultRuns;
  int row_stride = kDefaultRowStride;
};

struct Row {
  int width, height, gaussians, threads;
  const char* kernel;
  double forward_ms, backward_ms, total_ms, reference_ms;
  double vs_portable;  // portable total_ms / total_ms
};

using Clock = std::chrono::steady_clock;

double ms_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const size_t m = v.size() / 2;
  return v.size() % 2 == 1 ? v[m] : 0.5 * (v[m - 1] + v[m]);
}

bool parse_int(const char* s, int& out) {
  char* end = nullptr;
  const long v = std::strtol(s, &end, 10);
  if (end == s || *end != '\0' || v < 1 || v > 1000000) return false;
  out = static_cast<int>(v);
  return true;
}

bool parse_args(int argc, char** argv, Options& o) {
  bool runs_given = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--quick") {
      o.quick = true;
    } else if (a == "--json") {
      o.json = true;
    } else if (a == "--runs" && i + 1 < argc && parse_int(argv[i + 1], o.runs)) {
      runs_given = true;
      ++i;
    } else if (a == "--reference-rows-stride" && i + 1 < argc &&
               parse_int(argv[i + 1], o.row_stride)) {
      ++i;
    } else {
      std::fprintf(stderr, "usage: %s [--quick] [--json] [--runs N] [--reference-rows-stride N]\n",
                   argv[0]);
      return false;
    }
  }
  if (o.quick && !runs_given) o.runs = kQuickRuns;
  return true;
}

/// L1-like loss gradients: sign(rendered - target) / pixels with random signs.
struct LossGrad {
  std::vector<float> v_color, v_depth;
};

LossGrad l1_like_grad(int width, int height) {
  std::mt19937 rng(kSceneSeed);
  std::bernoulli_distribution coin(0.5);
  const size_t n = static_cast<size_t>(width) * height;
  const float g = 1.0f / static_cast<float>(n);
  LossGrad lg;
  for (size_t i = 0; i < 3 * n; ++i) lg.v_color.push_back(coin(rng) ? g : -g);
  for (size_t i = 0; i < n; ++i) lg.v_depth.push_back(coin(rng) ? g : -g);
  return lg;
}

double reference_ms(const test::RasterScene& scene, int row_stride) {
  test::RefSubset subset;
  int rows = 0;
  for (int y = 0; y < scene.camera.height; y += row_stride, ++rows) {
    for (int x = 0; x < scene.camera.width; ++x)
      subset.pixel_ids.push_back(y * scene.camera.width + x);
  }
  const test::RefView view{scene.camera, scene.T_c_w, {0.0, 0.0, 0.0}};
  const test::RefGaussians g = test::RefGaussians::from_map(scene.map);
  const Clock::time_point t0 = Clock::now();
  test::reference_render(g, view, raster::RasterConfig{}, subset);
  return ms_since(t0) * scene.camera.height / rows;
}

Row measure(const test::RasterScene& scene, int threads, raster::TileKernel kernel, int runs,
            double ref_ms) {
  ThreadPool pool(threads);
  raster::RasterConfig config;
  config.kernel = kernel;
  raster::Rasterizer rasterizer(config, pool);
  const raster::RenderView view{scene.camera, scene.T_c_w, Eigen::Vector3f::Zero()};
  const LossGrad lg = l1_like_grad(scene.camera.width, scene.camera.height);
  const raster::RenderGradInput grad_in{lg.v_color.data(), lg.v_depth.data(), nullptr};
  raster::RenderGradients grads;
  std::vector<double> fwd, bwd, total;
  for (int r = 0; r < kWarmupRuns + runs; ++r) {
    const Clock::time_point t0 = Clock::now();
    rasterizer.forward(scene.map, view);
    const double f = ms_since(t0);
    const Clock::time_point t1 = Clock::now();
    rasterizer.backward(grad_in, grads);
    const double b = ms_since(t1);
    const double t = ms_since(t0);
    if (r < kWarmupRuns) continue;
    fwd.push_back(f);
    bwd.push_back(b);
    total.push_back(t);
  }
  return {scene.camera.width,
          scene.camera.height,
          static_cast<int>(scene.map.size()),
          threads,
          kernel == raster::TileKernel::kAvx2 ? "avx2" : "portable",
          median(fwd),
          median(bwd),
          median(total),
          ref_ms,
          1.0};
}

void print_header(const Options& o) {
  const char* note =
      "reference_ms: double reference renderer (per pixel, per Gaussian, 1 thread) timed on every "
      "%d-th pixel row and scaled linearly to the full image";
  if (o.json) {
    std::fprintf(stderr, note, o.row_stride);
    std::fprintf(stderr, "\n");
    return;
  }
  std::printf("# splatmap_bench_raster: room-like scenes, median of %d runs after %d warm-up\n# ",
              o.runs, kWarmupRuns);
  std::printf(note, o.row_stride);
  std::printf("; ref/fwd = reference_ms / forward_ms\n");
  std::printf("%6s %6s %9s %7s %9s %11s %12s %9s %12s %13s %9s\n", "width", "height", "gaussians",
              "threads", "kernel", "forward_ms", "backward_ms", "total_ms", "vs_portable",
              "reference_ms", "ref/fwd");
}

void print_row(const Row& r, bool json) {
  if (json) {
    std::printf(
        "{\"width\": %d, \"height\": %d, \"gaussians\": %d, \"threads\": %d, \"kernel\": \"%s\", "
        "\"forward_ms\": %.3f, \"backward_ms\": %.3f, \"total_ms\": %.3f, \"vs_portable\": %.3f, "
        "\"reference_ms\": %.1f}\n",
        r.width, r.height, r.gaussians, r.threads, r.kernel, r.forward_ms, r.backward_ms,
        r.total_ms, r.vs_portable, r.reference_ms);
  } else {
    std::printf("%6d %6d %9d %7d %9s %11.2f %12.2f %9.2f %12.2f %13.1f %9.0f\n", r.width, r.height,
                r.gaussians, r.threads, r.kernel, r.forward_ms, r.backward_ms, r.total_ms,
                r.vs_portable, r.reference_ms, r.reference_ms / r.forward_ms);
  }
  std::fflush(stdout);
}

struct Config {
  int width, height, gaussians;
};

std::vector<Config> configs(bool quick) {
  if (quick) return {{320, 240, 50000}, {640, 480, 100000}};  // the two targets
  std::vector<Config> c;
  for (const auto& [w, h] : {std::pair{320, 240}, std::pair{640, 480}}) {
    for (int n : {25000, 50000, 100000, 200000}) c.push_back({w, h, n});
  }
  return c;
}

}  // namespace
}  // namespace splatmap

int main(int argc, char** argv) {
  using namespace splatmap;
  Options o;
  if (!parse_args(argc, argv, o)) return 2;
  print_header(o);
  for (const Config& c : configs(o.quick)) {
    const test::RasterScene scene =
        test::make_room_scene(c.gaussians, c.width, c.height, kSceneSeed);
    const double ref = reference_ms(scene, o.row_stride);
    for (int threads : {1, 2}) {
      const Row portable = measure(scene, threads, raster::TileKernel::kPortable, o.runs, ref);
      print_row(portable, o.json);
      if (!raster::tile_kernel_available(raster::TileKernel::kAvx2)) continue;
      Row avx2 = measure(scene, threads, raster::TileKernel::kAvx2, o.runs, ref);
      avx2.vs_portable = portable.total_ms / avx2.total_ms;
      print_row(avx2, o.json);
    }
  }
  return 0;
}
