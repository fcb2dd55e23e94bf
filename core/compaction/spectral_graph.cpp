#include "core/compaction/spectral_graph.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <nanoflann.hpp>

#include "core/common/executor.hpp"
#include "core/map/covariance_factor.hpp"

namespace splatmap {
namespace {

constexpr double kMinVariance = 1e-16;  // covariance eigenvalue floor before inverting, m^2
constexpr double kMinEigen = 1e-9;      // embedding eigenvalues below this carry no direction
constexpr int kLeafSize = 16;           // nanoflann leaf size

/// nanoflann adaptor over a span of points.
struct PointCloud {
  std::span<const Eigen::Vector3f> points;
  size_t kdtree_get_point_count() const { return points.size(); }
  float kdtree_get_pt(size_t i, size_t dim) const { return points[i][static_cast<int>(dim)]; }
  template <class Box>
  bool kdtree_get_bbox(Box&) const {
    return false;
  }
};
using KdTree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<float, PointCloud>,
                                                   PointCloud, 3, uint32_t>;

}  // namespace

GaussianGeometry gaussian_geometry(const GaussianMap& map, Executor& ex) {
  const size_t n = map.size();
  GaussianGeometry g;
  g.mean.resize(n);
  g.cov.resize(n);
  g.cov_inv.resize(n);
  g.rgb.resize(n);
  g.opacity.resize(n);
  const auto means = map.means();
  const auto log_s = map.log_scales();
  const auto quats = map.quats();
  const auto dc = map.sh_dc();
  const auto logits = map.opacity_logits();
  parallel_for(ex, static_cast<int64_t>(n), [&](int64_t ii) {
    const size_t i = static_cast<size_t>(ii);
    g.mean[i] = Eigen::Vector3f(means[3 * i], means[3 * i + 1], means[3 * i + 2]);
    const Eigen::Vector3f ls(log_s[3 * i], log_s[3 * i + 1], log_s[3 * i + 2]);
    const Eigen::Vector4f q(quats[4 * i], quats[4 * i + 1], quats[4 * i + 2], quats[4 * i + 3]);
    g.cov[i] = covariance_of(ls, q).cast<float>();
    g.cov_inv[i] = inverse_covariance(ls, q);
    for (int c = 0; c < 3; ++c) g.rgb[i][c] = sh_dc_to_rgb(dc[3 * i + c]);
    g.opacity[i] = sigmoid(logits[i]);
  });
  return g;
}

Eigen::Matrix3f inverse_covariance(const Eigen::Vector3f& log_scale, const Eigen::Vector4f& quat) {
  const Eigen::Vector3f ls = log_scale.cwiseMax(static_cast<float>(0.5 * std::log(kMinVariance)));
  return covariance_of(-ls, quat).cast<float>();  // R diag(1/s^2) R^T
}

float skl_divergence(const GaussianGeometry& g, size_t i, size_t j) {
  const Eigen::Vector3f d = g.mean[j] - g.mean[i];
  const float tr = (g.cov_inv[j].cwiseProduct(g.cov[i])).sum() +
                   (g.cov_inv[i].cwiseProduct(g.cov[j])).sum();  // symmetric: tr(A B) = sum A.*B
  const float maha = d.dot((g.cov_inv[i] + g.cov_inv[j]) * d);
  return std::max(0.0f, 0.5f * (tr + maha - 6.0f));
}

float affinity_exponent(const GaussianGeometry& g, size_t i, size_t j, const AffinityBandwidth& b) {
  return skl_divergence(g, i, j) / (b.sigma_geo * b.sigma_geo) +
         (g.rgb[i] - g.rgb[j]).squaredNorm() / (b.sigma_app * b.sigma_app);
}

KnnGraph knn_graph(std::span<const Eigen::Vector3f> points, int k, Executor& ex) {
  KnnGraph graph;
  graph.k = k;
  const size_t n = points.size();
  graph.neighbors.assign(n * static_cast<size_t>(k), 0);
  if (n == 0 || k <= 0) return graph;
  const PointCloud cloud{points};
  const KdTree tree(3, cloud, nanoflann::KDTreeSingleIndexAdaptorParams(kLeafSize));
  for_chunks(ex, static_cast<int64_t>(n), [&](int64_t b, int64_t e, int) {
    std::vector<uint32_t> idx(static_cast<size_t>(k) + 1);
    std::vector<float> d2(static_cast<size_t>(k) + 1);
    for (int64_t ii = b; ii < e; ++ii) {
      const uint32_t i = static_cast<uint32_t>(ii);
      const size_t found = tree.knnSearch(points[i].data(), idx.size(), idx.data(), d2.data());
      uint32_t* row = &graph.neighbors[i * static_cast<size_t>(k)];
      int r = 0;
      for (size_t f = 0; f < found && r < k; ++f) {
        if (idx[f] != i) row[r++] = idx[f];
      }
      for (; r < k; ++r) row[r] = i;
    }
  });
  return graph;
}

std::vector<uint32_t> nearest_points(std::span<const Eigen::Vector3f> refs,
                                     std::span<const Eigen::Vector3f> queries, Executor& ex) {
  SPLATMAP_CHECK(!refs.empty(), "nearest_points: no reference points");
  const PointCloud cloud{refs};
  const KdTree tree(3, cloud, nanoflann::KDTreeSingleIndexAdaptorParams(kLeafSize));
  std::vector<uint32_t> out(queries.size());
  parallel_for(ex, static_cast<int64_t>(queries.size()), [&](int64_t i) {
    float d2 = 0.0f;
    tree.knnSearch(queries[i].data(), 1, &out[i], &d2);
  });
  return out;
}

std::vector<uint32_t> farthest_point_sampling(std::span<const Eigen::Vector3f> points, size_t m) {
  const size_t n = points.size();
  std::vector<uint32_t> chosen;
  if (n == 0) return chosen;
  m = std::min(m, n);
  chosen.reserve(m);
  std::vector<float> d2(n, INFINITY);
  uint32_t next = 0;
  for (size_t c = 0; c < m; ++c) {
    chosen.push_back(next);
    const Eigen::Vector3f p = points[next];
    float best = -1.0f;
    for (size_t i = 0; i < n; ++i) {
      d2[i] = std::min(d2[i], (points[i] - p).squaredNorm());
      if (d2[i] > best) {
        best = d2[i];
        next = static_cast<uint32_t>(i);
      }
    }
  }
  return chosen;
}

AnchorGraph anchor_graph(const GaussianGeometry& g, std::span<const uint32_t> landmarks, int k,
                         const AffinityBandwidth& b, Executor& ex) {
  AnchorGraph a;
  const size_t n = g.mean.size();
  a.landmarks = landmarks.size();
  a.k = std::min<int>(k, static_cast<int>(landmarks.size()));
  a.anchor.assign(n * static_cast<size_t>(a.k), 0);
  a.weight.assign(n * static_cast<size_t>(a.k), 0.0f);
  if (n == 0 || a.k == 0) return a;
  std::vector<Eigen::Vector3f> lm(landmarks.size());
  for (size_t l = 0; l < landmarks.size(); ++l) lm[l] = g.mean[landmarks[l]];
  const PointCloud cloud{lm};
  const KdTree tree(3, cloud, nanoflann::KDTreeSingleIndexAdaptorParams(kLeafSize));
  const size_t k_a = static_cast<size_t>(a.k);
  for_chunks(ex, static_cast<int64_t>(n), [&](int64_t bgn, int64_t end, int) {
    std::vector<uint32_t> idx(k_a);
    std::vector<float> d2(k_a), expo(k_a);
    for (int64_t ii = bgn; ii < end; ++ii) {
      const size_t i = static_cast<size_t>(ii);
      const size_t found = tree.knnSearch(g.mean[i].data(), k_a, idx.data(), d2.data());
      float min_ex = INFINITY;
      for (size_t r = 0; r < found; ++r) {
        expo[r] = affinity_exponent(g, i, landmarks[idx[r]], b);
        min_ex = std::min(min_ex, expo[r]);
      }
      const float scale = 1.0f / std::max(1.0f, min_ex);  // per-row bandwidth (header)
      for (size_t r = 0; r < k_a; ++r) {
        const size_t f = std::min(r, found - 1);  // found >= 1: the tree is not empty
        a.anchor[i * k_a + r] = idx[f];
        a.weight[i * k_a + r] = r < found ? std::exp(-expo[f] * scale) : 0.0f;
      }
    }
  });
  return a;
}

std::vector<double> anchor_degrees(const AnchorGraph& a) {
  const size_t k = static_cast<size_t>(a.k);
  const size_t n = k > 0 ? a.anchor.size() / k : 0;
  std::vector<double> d(n, 0.0);  // C's row sums (header)
  for (size_t i = 0; i < n; ++i) {
    for (size_t q = 0; q < k; ++q) d[i] += a.weight[i * k + q];
  }
  return d;
}

std::vector<float> spectral_embedding(const AnchorGraph& a, int dims, int* dims_out) {
  const size_t k = static_cast<size_t>(a.k);
  const size_t n = k > 0 ? a.anchor.size() / k : 0;
  const size_t m = a.landmarks;
  dims = std::clamp<int>(std::min(dims, kMaxEmbeddingDims), 0, static_cast<int>(m) - 1);
  if (dims_out != nullptr) *dims_out = dims;
  std::vector<float> out(n * static_cast<size_t>(std::max(dims, 0)), 0.0f);
  if (n == 0 || dims <= 0) return out;
  std::vector<double> lambda(m, 0.0);
  for (size_t e = 0; e < n * k; ++e) lambda[a.anchor[e]] += a.weight[e];
  const std::vector<double> deg = anchor_degrees(a);
  // G = D^-1/2 C Lambda^-1/2 (sparse rows); M = G^T G, m x m.
  std::vector<float> gval(n * k);
  Eigen::MatrixXd M =
      Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(m), static_cast<Eigen::Index>(m));
  for (size_t i = 0; i < n; ++i) {
    const double di = deg[i] > 0.0 ? 1.0 / std::sqrt(deg[i]) : 0.0;
    for (size_t q = 0; q < k; ++q) {
      const uint32_t l = a.anchor[i * k + q];
      gval[i * k + q] = static_cast<float>(
          lambda[l] > 0.0 ? di * a.weight[i * k + q] / std::sqrt(lambda[l]) : 0.0);
    }
    for (size_t q = 0; q < k; ++q) {
      for (size_t r = 0; r < k; ++r) {
        M(a.anchor[i * k + q], a.anchor[i * k + r]) +=
            static_cast<double>(gval[i * k + q]) * gval[i * k + r];
      }
    }
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(M);  // ascending eigenvalues
  // Columns: the dims largest after the trivial top one, scaled by s^-1/2 (u = G v / sqrt(s)).
  Eigen::MatrixXd P(static_cast<Eigen::Index>(m), dims);
  for (int c = 0; c < dims; ++c) {
    const Eigen::Index col = static_cast<Eigen::Index>(m) - 2 - c;
    const double s = eig.eigenvalues()[col];
    P.col(c) = s > kMinEigen ? Eigen::VectorXd(eig.eigenvectors().col(col) / std::sqrt(s))
                             : Eigen::VectorXd::Zero(static_cast<Eigen::Index>(m));
  }
  using Row = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxEmbeddingDims, 1>;
  for (size_t i = 0; i < n; ++i) {
    Row u = Row::Zero(dims);
    for (size_t q = 0; q < k; ++q) u += gval[i * k + q] * P.row(a.anchor[i * k + q]).transpose();
    const double norm = u.norm();
    if (norm > 0.0) u /= norm;
    for (int c = 0; c < dims; ++c)
      out[i * static_cast<size_t>(dims) + c] = static_cast<float>(u[c]);
  }
  return out;
}

}  // namespace splatmap
