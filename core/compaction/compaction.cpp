#include "core/compaction/compaction.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>

#include "core/common/executor.hpp"
#include "core/compaction/compaction_detail.hpp"
#include "core/map/covariance_factor.hpp"

namespace splatmap {
namespace compaction_detail {
namespace {

constexpr double kMinOpacity = 0.01;  // floor of a merged opacity

}  // namespace

double importance(const GaussianMap& map, const GaussianGeometry& g, size_t i) {
  const GaussianStats& s = map.stats();
  const double mean_contribution =
      s.times_seen[i] > 0 ? s.contribution_sum[i] / static_cast<double>(s.times_seen[i]) : 1.0;
  return g.opacity[i] * mean_contribution;
}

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

void remove_lowest(std::vector<std::pair<double, uint32_t>> scored, size_t count,
                   std::vector<uint32_t>& removed) {
  count = std::min(count, scored.size());
  std::partial_sort(scored.begin(), scored.begin() + static_cast<ptrdiff_t>(count), scored.end());
  for (size_t k = 0; k < count; ++k) removed.push_back(scored[k].second);
}

}  // namespace compaction_detail

namespace {

using compaction_detail::Grouping;
using compaction_detail::importance;
using compaction_detail::merge_members;
using compaction_detail::Merged;
using compaction_detail::remove_lowest;

/// The MapEdit of a grouping: members and removed Gaussians leave, each group is appended.
MapEdit make_edit(const GaussianMap& map, const GaussianGeometry& g, const Grouping& grouping,
                  const CompactionConfig& c, Executor& ex) {
  MapEdit edit;
  edit.keep.assign(map.size(), 1);
  edit.added = GaussianMap(map.sh_degree());
  const size_t num_groups = grouping.groups.size();
  edit.added.resize(num_groups);
  const size_t rest = map.sh_rest_stride();
  std::vector<std::vector<double>> weights(num_groups);
  parallel_for(ex, static_cast<int64_t>(num_groups), [&](int64_t gi) {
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
      s.optimised_steps[o] = std::max(s.optimised_steps[o], src.optimised_steps[i]);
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

Grouping group_kmeans(const GaussianGeometry& g, size_t target, const CompactionConfig& c,
                      Executor& ex) {
  const size_t n = g.mean.size();
  std::vector<uint32_t> order(n);
  std::iota(order.begin(), order.end(), 0u);
  std::mt19937 rng(c.seed);
  std::shuffle(order.begin(), order.end(), rng);
  std::vector<Eigen::Vector3f> centres(target);
  for (size_t k = 0; k < target; ++k) centres[k] = g.mean[order[k]];
  std::vector<uint32_t> assign;
  for (int it = 0; it < c.kmeans_iterations; ++it) {
    assign = nearest_points(centres, g.mean, ex);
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
                        Executor& ex, CompactionReport* report) {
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
  const GaussianGeometry g = gaussian_geometry(map, ex);
  Grouping grouping;
  if (target == 0) {  // nothing may stay: delete every Gaussian
    grouping.removed.resize(n);
    std::iota(grouping.removed.begin(), grouping.removed.end(), 0u);
  } else {
    switch (config.method) {
      case CompactionMethod::kMasc:
        grouping = compaction_detail::group_masc(map, g, target, config, ex);
        break;
      case CompactionMethod::kKmeans:
        grouping = group_kmeans(g, target, config, ex);
        break;
      default:
        grouping = group_deletion(map, g, target, config);
        break;
    }
  }
  edit = make_edit(map, g, grouping, config, ex);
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
