#include "core/raster/binning.hpp"

#include <algorithm>
#include <cmath>

#include "core/common/check.hpp"

namespace splatmap::raster {
namespace {

constexpr int kRadixBits = 11;  // 3 passes over a 32-bit key; 8 KiB histogram stays in L1
constexpr int kRadixBuckets = 1 << kRadixBits;
constexpr int kKeyBits = 32;
constexpr int kRadixPasses = (kKeyBits + kRadixBits - 1) / kRadixBits;

/// Minimum of q on the segment x = const, y in [y0, y1] (dx fixed; convex in dy).
double edge_min_x(const SupportEllipse& e, double x, double y0, double y1) {
  const double dx = x - e.mx;
  const double dy = std::clamp(-e.b * dx / e.c, y0 - e.my, y1 - e.my);
  return e.a * dx * dx + 2.0 * e.b * dx * dy + e.c * dy * dy;
}

/// Minimum of q on the segment y = const, x in [x0, x1].
double edge_min_y(const SupportEllipse& e, double y, double x0, double x1) {
  const double dy = y - e.my;
  const double dx = std::clamp(-e.b * dy / e.a, x0 - e.mx, x1 - e.mx);
  return e.a * dx * dx + 2.0 * e.b * dx * dy + e.c * dy * dy;
}

}  // namespace

PixelRect support_pixel_rect(const SupportEllipse& e, double cov_xx, double cov_yy, int width,
                             int height) {
  const double ex = std::sqrt(e.q_max * cov_xx), ey = std::sqrt(e.q_max * cov_yy);
  PixelRect r;
  // Clamp in double before converting so far-away means cannot overflow int.
  r.x0 = static_cast<int>(std::max(0.0, std::ceil(e.mx - ex)));
  r.y0 = static_cast<int>(std::max(0.0, std::ceil(e.my - ey)));
  r.x1 = static_cast<int>(std::min(width - 1.0, std::floor(e.mx + ex)));
  r.y1 = static_cast<int>(std::min(height - 1.0, std::floor(e.my + ey)));
  return r;
}

bool ellipse_hits_rect(const SupportEllipse& e, double x0, double y0, double x1, double y1) {
  if (e.mx >= x0 && e.mx <= x1 && e.my >= y0 && e.my <= y1) return true;
  // The convex q attains its minimum over the box on the boundary when the centre is outside.
  const double q = std::min(std::min(edge_min_x(e, x0, y0, y1), edge_min_x(e, x1, y0, y1)),
                            std::min(edge_min_y(e, y0, x0, x1), edge_min_y(e, y1, x0, x1)));
  return q <= e.q_max;
}

void sort_by_depth(std::vector<int32_t>& ids, DepthSortBuffers& buf) {
  const size_t n = ids.size();
  SPLATMAP_CHECK(buf.keys.size() == n, "sort_by_depth: one key per id");
  if (n == 0) return;
  buf.keys_tmp.resize(n);
  buf.ids_tmp.resize(n);
  const auto digit = [](uint32_t key, int shift) { return (key >> shift) & (kRadixBuckets - 1); };
  // All digit histograms in one pass over the keys.
  buf.hist.assign(static_cast<size_t>(kRadixPasses) * kRadixBuckets, 0);
  for (size_t i = 0; i < n; ++i) {
    for (int p = 0; p < kRadixPasses; ++p) {
      ++buf.hist[static_cast<size_t>(p) * kRadixBuckets + digit(buf.keys[i], p * kRadixBits)];
    }
  }
  for (int p = 0; p < kRadixPasses; ++p) {
    const int shift = p * kRadixBits;
    uint32_t* hist = &buf.hist[static_cast<size_t>(p) * kRadixBuckets];
    if (hist[digit(buf.keys[0], shift)] == n) continue;  // one digit
    uint32_t sum = 0;
    for (int b = 0; b < kRadixBuckets; ++b) {
      const uint32_t here = hist[b];
      hist[b] = sum;
      sum += here;
    }
    for (size_t i = 0; i < n; ++i) {
      const uint32_t pos = hist[digit(buf.keys[i], shift)]++;
      buf.keys_tmp[pos] = buf.keys[i];
      buf.ids_tmp[pos] = ids[i];
    }
    buf.keys.swap(buf.keys_tmp);
    ids.swap(buf.ids_tmp);
  }
}

void TileBins::build_tile_lists(std::span<const int32_t> depth_order, int num_tiles, Executor& ex) {
  const size_t entries = entry_tile.size();
  const auto tiles = static_cast<size_t>(num_tiles);
  const auto chunks = static_cast<size_t>(ex.concurrency());
  const auto n = static_cast<int64_t>(depth_order.size());
  // Entries per (chunk of depth_order, tile); then each chunk writes after the earlier chunks,
  // so every tile's list is in depth order whatever the chunking.
  chunk_cursor.assign(chunks * tiles, 0);
  for_chunks(ex, n, [&](int64_t b, int64_t e, int c) {
    int32_t* count = &chunk_cursor[static_cast<size_t>(c) * tiles];
    for (auto i = static_cast<size_t>(b); i < static_cast<size_t>(e); ++i) {
      const auto g = static_cast<size_t>(depth_order[i]);
      for (int32_t k = entry_offset[g]; k < entry_offset[g + 1]; ++k) {
        ++count[static_cast<size_t>(entry_tile[static_cast<size_t>(k)])];
      }
    }
  });
  tile_start.assign(tiles + 1, 0);
  int32_t sum = 0;
  for (size_t t = 0; t < tiles; ++t) {
    tile_start[t] = sum;
    for (size_t c = 0; c < chunks; ++c) {
      const int32_t here = chunk_cursor[c * tiles + t];
      chunk_cursor[c * tiles + t] = sum;
      sum += here;
    }
  }
  tile_start[tiles] = sum;
  SPLATMAP_CHECK(static_cast<size_t>(sum) == entries, "build_tile_lists: entries not listed");
  tile_gauss.resize(entries);
  tile_entry.resize(entries);
  for_chunks(ex, n, [&](int64_t b, int64_t e, int c) {
    int32_t* cursor = &chunk_cursor[static_cast<size_t>(c) * tiles];
    for (auto i = static_cast<size_t>(b); i < static_cast<size_t>(e); ++i) {
      const int32_t g = depth_order[i];
      const auto gi = static_cast<size_t>(g);
      for (int32_t k = entry_offset[gi]; k < entry_offset[gi + 1]; ++k) {
        const int32_t pos = cursor[static_cast<size_t>(entry_tile[static_cast<size_t>(k)])]++;
        tile_gauss[static_cast<size_t>(pos)] = g;
        tile_entry[static_cast<size_t>(pos)] = k;
      }
    }
  });
}

}  // namespace splatmap::raster
