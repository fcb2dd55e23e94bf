// The statistical topology graph and its anchor-graph Nystrom embedding
// (core/compaction/spectral_graph.hpp): SKL against its closed form, kNN and farthest-point
// sampling on a grid, no degenerate row on a real seeded map, and an embedding that tells two
// parallel surfaces apart.
#include <gtest/gtest.h>

#include <cmath>

#include "core/compaction/spectral_graph.hpp"
#include "core/map/covariance_factor.hpp"
#include "service/runtime/thread_pool.hpp"
#include "tests/mapping/mapping_fixtures.hpp"

namespace splatmap {
namespace {

void add(GaussianMap& map, const Eigen::Vector3f& mean, const Eigen::Vector3f& sd,
         const Eigen::Vector3f& rgb = Eigen::Vector3f::Constant(0.5f)) {
  GaussianParams p;
  p.mean = mean;
  p.log_scale = sd.array().log().matrix();
  p.opacity_logit = logit(0.9f);
  for (int c = 0; c < 3; ++c) p.sh_dc[c] = rgb_to_sh_dc(rgb[c]);
  map.push_back(p);
}

TEST(SpectralGraph, SklMatchesItsClosedForm) {
  GaussianMap map;
  add(map, Eigen::Vector3f(0, 0, 0), Eigen::Vector3f(0.01f, 0.02f, 0.001f));
  add(map, Eigen::Vector3f(0.005f, 0, 0.001f), Eigen::Vector3f(0.02f, 0.01f, 0.002f));
  add(map, Eigen::Vector3f(0, 0, 0), Eigen::Vector3f(0.01f, 0.02f, 0.001f));
  const GaussianGeometry g = gaussian_geometry(map, serial());
  // Axis-aligned: tr terms sum (a_k/b_k + b_k/a_k) over variances, Mahalanobis sum d_k^2 (1/a_k +
  // 1/b_k), D = (tr + maha - 6) / 2.
  const double a[3] = {1e-4, 4e-4, 1e-6}, b[3] = {4e-4, 1e-4, 4e-6}, d[3] = {0.005, 0, 0.001};
  double tr = 0, maha = 0;
  for (int k = 0; k < 3; ++k) {
    tr += a[k] / b[k] + b[k] / a[k];
    maha += d[k] * d[k] * (1 / a[k] + 1 / b[k]);
  }
  EXPECT_NEAR(skl_divergence(g, 0, 1), 0.5 * (tr + maha - 6), 1e-3 * 0.5 * (tr + maha - 6));
  EXPECT_FLOAT_EQ(skl_divergence(g, 0, 1), skl_divergence(g, 1, 0));
  EXPECT_NEAR(skl_divergence(g, 0, 2), 0.0, 1e-4);
}

TEST(SpectralGraph, KnnAndFarthestPointSamplingOnAGrid) {
  ThreadPool two(2);
  std::vector<Eigen::Vector3f> points;
  for (int y = 0; y < 20; ++y) {
    for (int x = 0; x < 20; ++x) points.emplace_back(0.01f * x, 0.01f * y, 0.0f);
  }
  const KnnGraph knn = knn_graph(points, 4, two);
  const size_t centre = 10 * 20 + 10;
  for (int r = 0; r < 4; ++r) {
    const Eigen::Vector3f d = points[knn.neighbors[centre * 4 + r]] - points[centre];
    EXPECT_NEAR(d.norm(), 0.01f, 1e-6f);  // the four grid neighbours
  }
  const std::vector<uint32_t> fps = farthest_point_sampling(points, 4);
  ASSERT_EQ(fps.size(), 4u);
  EXPECT_EQ(fps[0], 0u);
  EXPECT_EQ(fps[1], 399u);  // the opposite corner
  EXPECT_EQ(farthest_point_sampling(points, 1000).size(), points.size());
}

TEST(SpectralGraph, AnchorGraphOfASeededMapHasNoDegenerateRow) {
  ThreadPool two(2);
  const Keyframe kf = test::trajectory_keyframe(0, 0.0);
  Mapper mapper(test::test_mapper_config(0), test::test_raster_config());
  mapper.add_keyframe(kf);
  const GaussianMap& map = mapper.map();
  ASSERT_GT(map.size(), 3000u);
  const GaussianGeometry g = gaussian_geometry(map, two);
  const std::vector<uint32_t> landmarks = farthest_point_sampling(g.mean, map.size() / 50);
  const AnchorGraph a = anchor_graph(g, landmarks, 4, AffinityBandwidth{}, two);
  const std::vector<double> degrees = anchor_degrees(a);
  for (size_t i = 0; i < map.size(); ++i) {
    float best = 0.0f;
    for (int q = 0; q < a.k; ++q) best = std::max(best, a.weight[i * a.k + q]);
    ASSERT_GE(best, std::exp(-1.0f) - 1e-6f) << "row " << i;
    ASSERT_GT(degrees[i], 0.0) << "row " << i;
  }
  int dims = 0;
  const std::vector<float> emb = spectral_embedding(a, 8, &dims);
  ASSERT_EQ(dims, 8);
  for (size_t i = 0; i < map.size(); ++i) {
    double norm = 0.0;
    for (int c = 0; c < dims; ++c) {
      ASSERT_TRUE(std::isfinite(emb[i * dims + c]));
      norm += emb[i * dims + c] * emb[i * dims + c];
    }
    ASSERT_NEAR(norm, 1.0, 1e-4) << "row " << i;
  }
}

TEST(SpectralGraph, EmbeddingSeparatesTwoParallelSurfaces) {
  // Two 30 x 30 grids of thin discs 2 cm apart (a thin wall): close in space, far in SKL.
  GaussianMap map;
  for (int layer = 0; layer < 2; ++layer) {
    for (int y = 0; y < 30; ++y) {
      for (int x = 0; x < 30; ++x) {
        add(map, Eigen::Vector3f(0.004f * x, 0.004f * y, 0.02f * layer),
            Eigen::Vector3f(0.003f, 0.003f, 0.0003f));
      }
    }
  }
  const GaussianGeometry g = gaussian_geometry(map, serial());
  const std::vector<uint32_t> landmarks = farthest_point_sampling(g.mean, 40);
  const AnchorGraph a = anchor_graph(g, landmarks, 6, AffinityBandwidth{}, serial());
  int dims = 0;
  const std::vector<float> emb = spectral_embedding(a, 4, &dims);
  // The same (x, y) on the two layers is further apart in the embedding than grid neighbours.
  double across = 0.0, along = 0.0;
  int count = 0;
  for (int y = 0; y < 30; ++y) {
    for (int x = 0; x + 1 < 30; ++x) {
      const size_t i = y * 30 + x, j = 900 + i, k = i + 1;
      double d_across = 0.0, d_along = 0.0;
      for (int c = 0; c < dims; ++c) {
        d_across += std::pow(emb[i * dims + c] - emb[j * dims + c], 2);
        d_along += std::pow(emb[i * dims + c] - emb[k * dims + c], 2);
      }
      across += d_across;
      along += d_along;
      ++count;
    }
  }
  EXPECT_GT(across / count, 20.0 * along / count);
}

}  // namespace
}  // namespace splatmap
