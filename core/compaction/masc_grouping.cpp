// MASC's grouping (compaction.hpp): the topology graph and spectral embedding
// (spectral_graph.hpp), then graph-constrained agglomeration in rounds of greedy matching.
#include <algorithm>
#include <cmath>

#include "core/common/executor.hpp"
#include "core/compaction/compaction_detail.hpp"
#include "core/map/covariance_factor.hpp"

namespace splatmap::compaction_detail {
namespace {

constexpr int kMaxRounds = 8;            // agglomeration rounds at most (2^8 > any group cap)
constexpr int kMinLandmarks = 16;        // fewer landmarks give no useful embedding
constexpr double kTinySpectral = 1e-12;  // mean spectral distance below this: term off

/// Sorted unique undirected edges (a < b) of a kNN graph.
std::vector<uint64_t> knn_edges(const KnnGraph& knn, size_t n) {
  std::vector<uint64_t> edges;
  edges.reserve(n * static_cast<size_t>(knn.k));
  for (size_t i = 0; i < n; ++i) {
    for (int r = 0; r < knn.k; ++r) {
      const uint64_t j = knn.neighbors[i * static_cast<size_t>(knn.k) + static_cast<size_t>(r)];
      if (j != i) edges.push_back(std::min<uint64_t>(i, j) << 32 | std::max<uint64_t>(i, j));
    }
  }
  std::sort(edges.begin(), edges.end());
  edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
  return edges;
}

/// The graph of one agglomeration round: nodes (groups of original Gaussians) and their edges.
struct NodeGraph {
  GaussianGeometry nodes;                      // the merged Gaussian of each node
  std::vector<float> emb;                      // [nodes, dims] mean spectral coordinates
  std::vector<std::vector<uint32_t>> members;  // original indices of each node
  std::vector<double> importance;              // summed importance of each node's members
  std::vector<uint64_t> edges;                 // a << 32 | b, a < b, unique
  size_t dims = 0;
};

/// Candidate edges of `graph` in merge-cost order (compaction.hpp), as edge indices.
std::vector<uint32_t> merge_order(const NodeGraph& graph, const CompactionConfig& c, Executor& ex) {
  const AffinityBandwidth bw{static_cast<float>(c.sigma_geo), static_cast<float>(c.sigma_app)};
  const std::vector<uint64_t>& edges = graph.edges;
  const size_t d = graph.dims;
  std::vector<float> expo(edges.size()), sd(edges.size());
  parallel_for(ex, static_cast<int64_t>(edges.size()), [&](int64_t e) {
    const size_t a = edges[e] >> 32, b = edges[e] & 0xffffffffu;
    expo[e] =
        graph.members[a].size() + graph.members[b].size() > static_cast<size_t>(c.max_group_size)
            ? INFINITY
            : affinity_exponent(graph.nodes, a, b, bw);
    float s = 0.0f;
    for (size_t k = 0; k < d; ++k) {
      const float diff = graph.emb[a * d + k] - graph.emb[b * d + k];
      s += diff * diff;
    }
    sd[e] = s;
  });
  const auto pair_importance = [&](size_t e) {
    return graph.importance[edges[e] >> 32] + graph.importance[edges[e] & 0xffffffffu];
  };
  double sd_sum = 0.0, imp_sum = 0.0;
  size_t candidates = 0;
  for (size_t e = 0; e < edges.size(); ++e) {
    if (expo[e] <= c.max_merge_exponent) {
      sd_sum += sd[e];
      imp_sum += pair_importance(e);
      ++candidates;
    }
  }
  const double sd_mean = candidates > 0 ? sd_sum / static_cast<double>(candidates) : 0.0;
  const double sw = sd_mean > kTinySpectral ? c.spectral_weight / sd_mean : 0.0;
  const double imp_mean = candidates > 0 ? imp_sum / static_cast<double>(candidates) : 0.0;
  const double iw = imp_mean > 0.0 ? c.importance_weight / imp_mean : 0.0;
  std::vector<std::pair<float, uint32_t>> order;
  order.reserve(candidates);
  for (size_t e = 0; e < edges.size(); ++e) {
    if (expo[e] <= c.max_merge_exponent) {
      const double scale = (1.0 - c.importance_weight) + iw * pair_importance(e);
      order.push_back(
          {static_cast<float>((expo[e] + sw * sd[e]) * scale), static_cast<uint32_t>(e)});
    }
  }
  std::sort(order.begin(), order.end());
  std::vector<uint32_t> out(order.size());
  for (size_t k = 0; k < order.size(); ++k) out[k] = order[k].second;
  return out;
}

/// The nodes after merging each node a with partner[a] (-1 = none); new_id maps old to new.
NodeGraph merged_graph(const GaussianGeometry& g, const CompactionConfig& c, Executor& ex,
                       const NodeGraph& graph, const std::vector<int64_t>& partner) {
  const size_t n = graph.members.size(), d = graph.dims;
  const auto second = [&](size_t a) {
    return partner[a] >= 0 && static_cast<int64_t>(a) > partner[a];
  };
  std::vector<uint32_t> new_id(n);  // a merged pair becomes the node of its smaller index
  size_t next = 0;
  for (size_t a = 0; a < n; ++a) {
    if (!second(a)) new_id[a] = static_cast<uint32_t>(next++);
  }
  for (size_t a = 0; a < n; ++a) {
    if (second(a)) new_id[a] = new_id[partner[a]];
  }
  NodeGraph out;
  out.dims = d;
  out.members.resize(next);
  out.importance.assign(next, 0.0);
  out.emb.assign(next * d, 0.0f);
  for (size_t a = 0; a < n; ++a) {
    std::vector<uint32_t>& m = out.members[new_id[a]];
    m.insert(m.end(), graph.members[a].begin(), graph.members[a].end());
    out.importance[new_id[a]] += graph.importance[a];
    for (size_t k = 0; k < d; ++k) {
      out.emb[new_id[a] * d + k] += graph.members[a].size() * graph.emb[a * d + k];
    }
  }
  GaussianGeometry& nn = out.nodes;
  nn.mean.resize(next);
  nn.cov.resize(next);
  nn.cov_inv.resize(next);
  nn.rgb.resize(next);
  nn.opacity.resize(next);
  parallel_for(ex, static_cast<int64_t>(n), [&](int64_t aa) {
    const size_t a = static_cast<size_t>(aa), o = new_id[a];
    if (second(a)) return;  // done by its partner
    float norm = 0.0f;
    for (size_t k = 0; k < d; ++k) norm += out.emb[o * d + k] * out.emb[o * d + k];
    if (norm > 0.0f) {
      for (size_t k = 0; k < d; ++k) out.emb[o * d + k] /= std::sqrt(norm);
    }
    if (partner[a] < 0) {
      nn.mean[o] = graph.nodes.mean[a];
      nn.cov[o] = graph.nodes.cov[a];
      nn.cov_inv[o] = graph.nodes.cov_inv[a];
      nn.rgb[o] = graph.nodes.rgb[a];
      nn.opacity[o] = graph.nodes.opacity[a];
      return;
    }
    const Merged m = merge_members(g, out.members[o], c);
    nn.mean[o] = m.mean.cast<float>();
    nn.cov[o] = m.cov.cast<float>();
    const ScaleRotation sr = factor_covariance(m.cov);
    nn.cov_inv[o] = inverse_covariance(sr.log_scale, sr.quat);
    nn.rgb[o] = Eigen::Vector3f::Zero();
    for (size_t k = 0; k < out.members[o].size(); ++k) {
      nn.rgb[o] += static_cast<float>(m.w[k]) * g.rgb[out.members[o][k]];
    }
    nn.opacity[o] = static_cast<float>(m.opacity);
  });
  out.edges.reserve(graph.edges.size());
  for (uint64_t e : graph.edges) {
    const uint64_t a = new_id[e >> 32], b = new_id[e & 0xffffffffu];
    if (a != b) out.edges.push_back(std::min(a, b) << 32 | std::max(a, b));
  }
  std::sort(out.edges.begin(), out.edges.end());
  out.edges.erase(std::unique(out.edges.begin(), out.edges.end()), out.edges.end());
  return out;
}

/// One agglomeration round (compaction.hpp): a greedy matching in cost order, at most `need`
/// merges. Returns the merges made; `graph` becomes the merged graph.
size_t agglomerate_round(const GaussianGeometry& g, const CompactionConfig& c, size_t need,
                         Executor& ex, NodeGraph& graph) {
  std::vector<int64_t> partner(graph.members.size(), -1);
  size_t merges = 0;
  for (uint32_t e : merge_order(graph, c, ex)) {
    if (merges >= need) break;
    const size_t a = graph.edges[e] >> 32, b = graph.edges[e] & 0xffffffffu;
    if (partner[a] >= 0 || partner[b] >= 0) continue;
    partner[a] = static_cast<int64_t>(b);
    partner[b] = static_cast<int64_t>(a);
    ++merges;
  }
  if (merges > 0) graph = merged_graph(g, c, ex, graph, partner);
  return merges;
}

}  // namespace

Grouping group_masc(const GaussianMap& map, const GaussianGeometry& g, size_t target,
                    const CompactionConfig& c, Executor& ex) {
  Grouping out;
  const size_t n = map.size();
  const KnnGraph knn = knn_graph(g.mean, c.knn, ex);
  const size_t m =
      std::clamp<size_t>(static_cast<size_t>(c.landmark_fraction * n),
                         std::min<size_t>(kMinLandmarks, n), static_cast<size_t>(c.max_landmarks));
  const std::vector<uint32_t> landmarks = farthest_point_sampling(g.mean, m);
  out.landmarks = static_cast<int>(landmarks.size());
  const AffinityBandwidth bw{static_cast<float>(c.sigma_geo), static_cast<float>(c.sigma_app)};
  const AnchorGraph anchors = anchor_graph(g, landmarks, c.anchor_neighbors, bw, ex);
  int dims = 0;
  NodeGraph graph;
  graph.emb = spectral_embedding(anchors, c.embedding_dims, &dims);
  graph.dims = static_cast<size_t>(dims);
  graph.nodes = g;
  graph.members.resize(n);
  graph.importance.resize(n);
  for (size_t i = 0; i < n; ++i) {
    graph.members[i] = {static_cast<uint32_t>(i)};
    graph.importance[i] = importance(map, g, i);
  }
  graph.edges = knn_edges(knn, n);
  size_t need = n - target;
  for (; out.rounds < kMaxRounds && need > 0; ++out.rounds) {
    const size_t merged = agglomerate_round(g, c, need, ex, graph);
    if (merged == 0) break;
    need -= merged;
  }
  std::vector<std::vector<uint32_t>>& members = graph.members;
  std::vector<std::pair<double, uint32_t>> scored;  // nodes by importance, for deletion
  for (size_t a = 0; a < members.size(); ++a) {
    scored.push_back({graph.importance[a], static_cast<uint32_t>(a)});
  }
  std::vector<uint32_t> removed_nodes;
  remove_lowest(std::move(scored), need, removed_nodes);
  std::vector<uint8_t> is_removed(members.size(), 0);
  for (uint32_t a : removed_nodes) is_removed[a] = 1;
  for (size_t a = 0; a < members.size(); ++a) {
    if (is_removed[a]) {
      out.removed.insert(out.removed.end(), members[a].begin(), members[a].end());
    } else if (members[a].size() >= 2) {
      out.groups.push_back(std::move(members[a]));
    }
  }
  return out;
}

}  // namespace splatmap::compaction_detail
