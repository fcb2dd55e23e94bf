#include "core/compaction/compaction.hpp"

#include <algorithm>
#include <cmath>
#include <nanoflann.hpp>
#include <numeric>
#include <random>

#include "core/common/parallel_for.hpp"
#include "core/compaction/spectral_graph.hpp"
#include "core/map/covariance_factor.hpp"

namespace splatmap {
namespace {

constexpr int kMaxRounds = 8;            // agglomeration rounds at most (2^8 > any group cap)
constexpr int kMinLandmarks = 16;        // fewer landmarks give no useful embedding
constexpr double kMinOpacity = 0.01;     // floor of a merged opacity
constexpr double kTinySpectral = 1e-12;  // mean spectral distance below this: term off

/// Importance of Gaussian i for deletion: opacity x mean contribution (opacity alone if unseen).
double importance(const GaussianMap& map, const GaussianGeometry& g, size_t i) {
  const GaussianStats& s = map.stats();
  const double mean_contribution =
      s.times_seen[i] > 0 ? s.contribution_sum[i] / static_cast<double>(s.times_seen[i]) : 1.0;
  return g.opacity[i] * mean_contribution;
}

/// A merged Gaussian in double precision, with its members' weights.
struct Merged {
  Eigen::Vector3d mean;
  Eigen::Matrix3d cov;
  double opacity = 0.0;
  std::vector<double> w;
};

Merged merge_members(const GaussianGeometry& g, std::span<const uint32_t> members,
                     const CompactionConfig& c) {
  std::vector<MergeInput> in(members.size());
  std::vector<Eigen::Matrix3d> covs(members.size());
  for (size_t k = 0; k < members.size(); ++k) {
    in[k] = {g.mean[members[k]].cast<double>(), g.cov[members[k]].cast<double>(),
             g.opacity[members[k]]};
    covs[k] = in[k].cov;
  }
  Merged m;
  m.w.resize(members.size());
  merge_weights(in, m.w);
  m.mean = Eigen::Vector3d::Zero();
  for (size_t k = 0; k < in.size(); ++k) m.mean += m.w[k] * in[k].mean;
  m.cov = c.merge_covariance == MergeCovariance::kBarycenter ? bures_barycenter(covs, m.w)
                                                             : mixture_covariance(in, m.w, m.mean);
  const Eigen::Matrix3d cov = m.cov;
  m.opacity = mass_preserving_opacity(in, m.mean, cov, kMinOpacity, c.max_opacity, &m.cov);
  return m;
}

/// Groups of original indices; the result of every method before it becomes a MapEdit.
struct Grouping {
  std::vector<std::vector<uint32_t>> groups;  // merged into one Gaussian each (size >= 2)
  std::vector<uint32_t> removed;              // deleted outright
  int rounds = 0;
  int landmarks = 0;
};

/// The MapEdit of a grouping: members and removed Gaussians leave, each group is appended.
MapEdit make_edit(const GaussianMap& map, const GaussianGeometry& g, const Grouping& grouping,
                  const CompactionConfig& c, int num_threads) {
  MapEdit edit;
  edit.keep.assign(map.size(), 1);
  edit.added = GaussianMap(map.sh_degree());
  const size_t num_groups = grouping.groups.size();
  edit.added.resize(num_groups);
  const size_t rest = map.sh_rest_stride();
  std::vector<std::vector<double>> weights(num_groups);
  parallel_for(static_cast<int64_t>(num_groups), num_threads, [&](int64_t gi) {
    const std::vector<uint32_t>& members = grouping.groups[static_cast<size_t>(gi)];
    const Merged m = merge_members(g, members, c);
    const size_t o = static_cast<size_t>(gi);
    const ScaleRotation sr = factor_covariance(m.cov);
    for (int k = 0; k < 3; ++k) {
      edit.added.means()[3 * o + k] = static_cast<float>(m.mean[k]);
      edit.added.log_scales()[3 * o + k] = sr.log_scale[k];
    }
    for (int k = 0; k < 4; ++k) edit.added.quats()[4 * o + k] = sr.quat[k];
    edit.added.opacity_logits()[o] = logit(static_cast<float>(m.opacity));
    GaussianStats& s = edit.added.stats();
    const GaussianStats& src = map.stats();
    s.created_frame[o] = std::numeric_limits<int64_t>::max();
    s.depth_guessed[o] = 1;
    for (size_t k = 0; k < members.size(); ++k) {
      const size_t i = members[k];
      const float w = static_cast<float>(m.w[k]);
      for (int ch = 0; ch < 3; ++ch) edit.added.sh_dc()[3 * o + ch] += w * map.sh_dc()[3 * i + ch];
      for (size_t r = 0; r < rest; ++r) {
        edit.added.sh_rest()[rest * o + r] += w * map.sh_rest()[rest * i + r];
      }
      s.times_seen[o] = std::max(s.times_seen[o], src.times_seen[i]);
      s.contribution_sum[o] += src.contribution_sum[i];
      s.max_radius_px[o] = std::max(s.max_radius_px[o], src.max_radius_px[i]);
      s.created_frame[o] = std::min(s.created_frame[o], src.created_frame[i]);
      s.depth_guessed[o] = s.depth_guessed[o] && src.depth_guessed[i];
    }
    weights[o] = m.w;
  });
  for (size_t gi = 0; gi < num_groups; ++gi) {
    for (size_t k = 0; k < grouping.groups[gi].size(); ++k) {
      edit.keep[grouping.groups[gi][k]] = 0;
      edit.group_members.push_back(grouping.groups[gi][k]);
      edit.group_weights.push_back(static_cast<float>(weights[gi][k]));
    }
    edit.group_offsets.push_back(static_cast<uint32_t>(edit.group_members.size()));
  }
  for (uint32_t i : grouping.removed) edit.keep[i] = 0;
  return edit;
}

/// Appends the indices of the `count` lowest scores of `scored` (score, index) to `removed`.
void remove_lowest(std::vector<std::pair<double, uint32_t>> scored, size_t count,
                   std::vector<uint32_t>& removed) {
  count = std::min(count, scored.size());
  std::partial_sort(scored.begin(), scored.begin() + static_cast<ptrdiff_t>(count), scored.end());
  for (size_t k = 0; k < count; ++k) removed.push_back(scored[k].second);
}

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
std::vector<uint32_t> merge_order(const NodeGraph& graph, const CompactionConfig& c,
                                  int num_threads) {
  const AffinityBandwidth bw{static_cast<float>(c.sigma_geo), static_cast<float>(c.sigma_app)};
  const std::vector<uint64_t>& edges = graph.edges;
  const size_t d = graph.dims;
  std::vector<float> ex(edges.size()), sd(edges.size());
  parallel_for(static_cast<int64_t>(edges.size()), num_threads, [&](int64_t e) {
    const size_t a = edges[e] >> 32, b = edges[e] & 0xffffffffu;
    ex[e] =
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
    if (ex[e] <= c.max_merge_exponent) {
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
    if (ex[e] <= c.max_merge_exponent) {
      const double scale = (1.0 - c.importance_weight) + iw * pair_importance(e);
      order.push_back({static_cast<float>((ex[e] + sw * sd[e]) * scale), static_cast<uint32_t>(e)});
    }
  }
  std::sort(order.begin(), order.end());
  std::vector<uint32_t> out(order.size());
  for (size_t k = 0; k < order.size(); ++k) out[k] = order[k].second;
  return out;
}

/// The nodes after merging each node a with partner[a] (-1 = none); new_id maps old to new.
NodeGraph merged_graph(const GaussianGeometry& g, const CompactionConfig& c, int num_threads,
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
  parallel_for(static_cast<int64_t>(n), num_threads, [&](int64_t aa) {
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
    nn.cov_inv[o] = covariance_of(-sr.log_scale, sr.quat).cast<float>();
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
                         int num_threads, NodeGraph& graph) {
  std::vector<int64_t> partner(graph.members.size(), -1);
  size_t merges = 0;
  for (uint32_t e : merge_order(graph, c, num_threads)) {
    if (merges >= need) break;
    const size_t a = graph.edges[e] >> 32, b = graph.edges[e] & 0xffffffffu;
    if (partner[a] >= 0 || partner[b] >= 0) continue;
    partner[a] = static_cast<int64_t>(b);
    partner[b] = static_cast<int64_t>(a);
    ++merges;
  }
  if (merges > 0) graph = merged_graph(g, c, num_threads, graph, partner);
  return merges;
}

Grouping group_masc(const GaussianMap& map, const GaussianGeometry& g, size_t target,
                    const CompactionConfig& c, int num_threads) {
  Grouping out;
  const size_t n = map.size();
  const KnnGraph knn = knn_graph(g.mean, c.knn, num_threads);
  const size_t m =
      std::clamp<size_t>(static_cast<size_t>(c.landmark_fraction * n),
                         std::min<size_t>(kMinLandmarks, n), static_cast<size_t>(c.max_landmarks));
  const std::vector<uint32_t> landmarks = farthest_point_sampling(g.mean, m);
  out.landmarks = static_cast<int>(landmarks.size());
  const AffinityBandwidth bw{static_cast<float>(c.sigma_geo), static_cast<float>(c.sigma_app)};
  const AnchorGraph anchors = anchor_graph(g, landmarks, c.anchor_neighbors, bw, num_threads);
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
    const size_t merged = agglomerate_round(g, c, need, num_threads, graph);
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

/// nanoflann adaptor over a vector of points.
struct Points {
  const std::vector<Eigen::Vector3f>& p;
  size_t kdtree_get_point_count() const { return p.size(); }
  float kdtree_get_pt(size_t i, size_t dim) const { return p[i][static_cast<int>(dim)]; }
  template <class Box>
  bool kdtree_get_bbox(Box&) const {
    return false;
  }
};

Grouping group_kmeans(const GaussianGeometry& g, size_t target, const CompactionConfig& c,
                      int num_threads) {
  using Tree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<float, Points>,
                                                   Points, 3, uint32_t>;
  const size_t n = g.mean.size();
  std::vector<uint32_t> order(n);
  std::iota(order.begin(), order.end(), 0u);
  std::mt19937 rng(c.seed);
  std::shuffle(order.begin(), order.end(), rng);
  std::vector<Eigen::Vector3f> centres(target);
  for (size_t k = 0; k < target; ++k) centres[k] = g.mean[order[k]];
  std::vector<uint32_t> assign(n, 0);
  for (int it = 0; it < c.kmeans_iterations; ++it) {
    const Points cloud{centres};
    const Tree tree(3, cloud, nanoflann::KDTreeSingleIndexAdaptorParams(16));
    parallel_for(static_cast<int64_t>(n), num_threads, [&](int64_t i) {
      float d2 = 0.0f;
      tree.knnSearch(g.mean[i].data(), 1, &assign[i], &d2);
    });
    std::vector<Eigen::Vector3d> sum(target, Eigen::Vector3d::Zero());
    std::vector<uint32_t> count(target, 0);
    for (size_t i = 0; i < n; ++i) {
      sum[assign[i]] += g.mean[i].cast<double>();
      ++count[assign[i]];
    }
    for (size_t k = 0; k < target; ++k) {
      if (count[k] > 0) centres[k] = (sum[k] / count[k]).cast<float>();
    }
  }
  std::vector<std::vector<uint32_t>> clusters(target);
  for (size_t i = 0; i < n; ++i) clusters[assign[i]].push_back(static_cast<uint32_t>(i));
  Grouping out;
  for (auto& cl : clusters) {
    if (cl.size() >= 2) out.groups.push_back(std::move(cl));
  }
  return out;
}

Grouping group_deletion(const GaussianMap& map, const GaussianGeometry& g, size_t target,
                        const CompactionConfig& c) {
  const size_t n = map.size();
  std::vector<std::pair<double, uint32_t>> scored(n);
  std::mt19937 rng(c.seed);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  for (size_t i = 0; i < n; ++i) {
    scored[i] = {c.method == CompactionMethod::kRandom ? uniform(rng) : importance(map, g, i),
                 static_cast<uint32_t>(i)};
  }
  Grouping out;
  remove_lowest(std::move(scored), n - target, out.removed);
  return out;
}

}  // namespace

std::string_view compaction_method_name(CompactionMethod m) {
  switch (m) {
    case CompactionMethod::kNone:
      return "none";
    case CompactionMethod::kMasc:
      return "masc";
    case CompactionMethod::kRandom:
      return "random";
    case CompactionMethod::kOpacity:
      return "opacity";
    case CompactionMethod::kKmeans:
      return "kmeans";
  }
  return "?";
}

MapEdit plan_compaction(const GaussianMap& map, size_t target, const CompactionConfig& config,
                        int num_threads, CompactionReport* report) {
  SPLATMAP_CHECK(!config.validate().has_value(), "plan_compaction: config does not validate");
  const size_t n = map.size();
  CompactionReport r;
  r.input = static_cast<int64_t>(n);
  MapEdit edit;
  if (target >= n || config.method == CompactionMethod::kNone) {
    edit.keep.assign(n, 1);
    edit.added = GaussianMap(map.sh_degree());
    r.output = r.input;
    if (report != nullptr) *report = r;
    return edit;
  }
  const GaussianGeometry g = gaussian_geometry(map, num_threads);
  Grouping grouping;
  if (target == 0) {  // nothing may stay: delete every Gaussian
    grouping.removed.resize(n);
    std::iota(grouping.removed.begin(), grouping.removed.end(), 0u);
  } else {
    switch (config.method) {
      case CompactionMethod::kMasc:
        grouping = group_masc(map, g, target, config, num_threads);
        break;
      case CompactionMethod::kKmeans:
        grouping = group_kmeans(g, target, config, num_threads);
        break;
      default:
        grouping = group_deletion(map, g, target, config);
        break;
    }
  }
  edit = make_edit(map, g, grouping, config, num_threads);
  r.removed = static_cast<int64_t>(grouping.removed.size());
  r.merged_groups = static_cast<int64_t>(grouping.groups.size());
  r.merged_members = static_cast<int64_t>(edit.group_members.size());
  r.output = r.input - r.removed - r.merged_members + r.merged_groups;
  r.rounds = grouping.rounds;
  r.landmarks = grouping.landmarks;
  if (report != nullptr) *report = r;
  return edit;
}

Status CompactionConfig::validate() const {
  const auto bad = [](const std::string& field, const std::string& bound, double value) {
    return Error{ErrorCode::kInvalidArgument,
                 "compaction." + field + " must be " + bound + ", got " + std::to_string(value)};
  };
  if (knn < 1) return bad("knn", ">= 1", knn);
  if (!(landmark_fraction > 0.0 && landmark_fraction <= 1.0)) {
    return bad("landmark_fraction", "in (0, 1]", landmark_fraction);
  }
  if (max_landmarks < 2) return bad("max_landmarks", ">= 2", max_landmarks);
  if (anchor_neighbors < 1) return bad("anchor_neighbors", ">= 1", anchor_neighbors);
  if (embedding_dims < 1 || embedding_dims > kMaxEmbeddingDims) {
    return bad("embedding_dims", "in [1, 16]", embedding_dims);
  }
  if (!(sigma_geo > 0.0 && std::isfinite(sigma_geo))) return bad("sigma_geo", "> 0", sigma_geo);
  if (!(sigma_app > 0.0 && std::isfinite(sigma_app))) return bad("sigma_app", "> 0", sigma_app);
  if (!(spectral_weight >= 0.0 && std::isfinite(spectral_weight))) {
    return bad("spectral_weight", "finite and >= 0", spectral_weight);
  }
  if (!(max_merge_exponent >= 0.0)) return bad("max_merge_exponent", ">= 0", max_merge_exponent);
  if (!(importance_weight >= 0.0 && importance_weight <= 1.0)) {
    return bad("importance_weight", "in [0, 1]", importance_weight);
  }
  if (max_group_size < 2) return bad("max_group_size", ">= 2", max_group_size);
  if (kmeans_iterations < 1) return bad("kmeans_iterations", ">= 1", kmeans_iterations);
  if (!(max_opacity > 0.0 && max_opacity < 1.0))
    return bad("max_opacity", "in (0, 1)", max_opacity);
  return std::nullopt;
}

}  // namespace splatmap
