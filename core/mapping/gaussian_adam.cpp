#include "core/mapping/gaussian_adam.hpp"

#include <algorithm>
#include <cmath>

#include "core/common/executor.hpp"

namespace splatmap {
namespace {

constexpr double kBeta1 = 0.9;    // Adam first-moment decay (Kingma & Ba defaults, as 3DGS)
constexpr double kBeta2 = 0.999;  // Adam second-moment decay
// Adam denominator epsilon; 3DGS uses 1e-15 because image-loss gradients per Gaussian are tiny
// (a mean over all pixels), and a larger epsilon would silently shrink the steps.
constexpr float kEps = 1e-15f;
constexpr std::array<size_t, 5> kStride = {3, 3, 4, 1, 3};  // floats per Gaussian per group
constexpr std::array<bool, 5> kWarmedUp = {true, false, false, false, true};  // means, SH DC

/// Adam update of `count` consecutive values.
inline void adam_values(float* param, const float* grad, float* m, float* v, size_t count, float lr,
                        float inv_bc1, float inv_bc2) {
  constexpr float b1 = static_cast<float>(kBeta1);
  constexpr float b2 = static_cast<float>(kBeta2);
  for (size_t k = 0; k < count; ++k) {
    const float g = grad[k];
    m[k] = b1 * m[k] + (1.0f - b1) * g;
    v[k] = b2 * v[k] + (1.0f - b2) * g * g;
    param[k] -= lr * (m[k] * inv_bc1) / (std::sqrt(v[k] * inv_bc2) + kEps);
  }
}

}  // namespace

void GaussianAdam::resize(size_t n) {
  for (int g = 0; g < kGroups; ++g) {
    m_[g].resize(kStride[g] * n, 0.0f);
    v_[g].resize(kStride[g] * n, 0.0f);
  }
  steps_.resize(n, 0);
}

void GaussianAdam::apply_remap(const std::vector<int32_t>& remap) {
  SPLATMAP_CHECK(remap.size() == size(), "GaussianAdam::apply_remap: remap size != state size");
  for (int g = 0; g < kGroups; ++g) {
    splatmap::apply_remap(remap, kStride[g], m_[g]);
    splatmap::apply_remap(remap, kStride[g], v_[g]);
  }
  splatmap::apply_remap(remap, 1, steps_);
}

void GaussianAdam::apply_edit(const MapEdit& edit) {
  SPLATMAP_CHECK(edit.keep.size() == size(), "GaussianAdam::apply_edit: edit size != state size");
  const size_t groups = edit.added.size();
  std::array<std::vector<float>, kGroups> m_new, v_new;
  std::vector<uint32_t> steps_new(groups, 0);
  for (int g = 0; g < kGroups; ++g) {
    m_new[g].assign(kStride[g] * groups, 0.0f);
    v_new[g].assign(kStride[g] * groups, 0.0f);
  }
  for (size_t a = 0; a < groups; ++a) {
    for (uint32_t e = edit.group_offsets[a]; e < edit.group_offsets[a + 1]; ++e) {
      const size_t i = edit.group_members[e];
      const float w = edit.group_weights[e];
      for (int g = 0; g < kGroups; ++g) {
        for (size_t k = 0; k < kStride[g]; ++k) {
          m_new[g][kStride[g] * a + k] += w * m_[g][kStride[g] * i + k];
          v_new[g][kStride[g] * a + k] += w * v_[g][kStride[g] * i + k];
        }
      }
      steps_new[a] = std::max(steps_new[a], steps_[i]);
    }
  }
  std::vector<int32_t> remap(edit.keep.size(), -1);
  int32_t next = 0;
  for (size_t i = 0; i < edit.keep.size(); ++i) {
    if (edit.keep[i] != 0) remap[i] = next++;
  }
  apply_remap(remap);
  for (int g = 0; g < kGroups; ++g) {
    m_[g].insert(m_[g].end(), m_new[g].begin(), m_new[g].end());
    v_[g].insert(v_[g].end(), v_new[g].begin(), v_new[g].end());
  }
  steps_.insert(steps_.end(), steps_new.begin(), steps_new.end());
}

void GaussianAdam::ensure_bias_table(uint32_t max_step) {
  if (inv_bc1_.size() > max_step) return;
  const size_t old = inv_bc1_.size();
  const size_t n = std::max<size_t>(2 * static_cast<size_t>(max_step), 64);
  inv_bc1_.resize(n);
  inv_bc2_.resize(n);
  for (size_t t = std::max<size_t>(old, 1); t < n; ++t) {
    const double dt = static_cast<double>(t);
    inv_bc1_[t] = static_cast<float>(1.0 / (1.0 - std::pow(kBeta1, dt)));
    inv_bc2_[t] = static_cast<float>(1.0 / (1.0 - std::pow(kBeta2, dt)));
  }
}

void GaussianAdam::step(const raster::RenderGradients& grads, std::span<const uint8_t> active,
                        const AdamRates& rates, Executor& ex, GaussianMap& map) {
  const size_t n = map.size();
  SPLATMAP_CHECK(size() == n && active.size() == n, "GaussianAdam::step: size mismatch");
  SPLATMAP_CHECK(grads.v_means.size() == 3 * n && grads.v_log_scales.size() == 3 * n &&
                     grads.v_quats.size() == 4 * n && grads.v_opacity_logits.size() == n &&
                     grads.v_sh_dc.size() == 3 * n,
                 "GaussianAdam::step: gradient arrays not sized to the map");
  uint32_t max_step = 0;
  for (uint32_t s : steps_) max_step = std::max(max_step, s);
  ensure_bias_table(max_step + 1);
  const std::array<float*, kGroups> params = {map.means().data(), map.log_scales().data(),
                                              map.quats().data(), map.opacity_logits().data(),
                                              map.sh_dc().data()};
  const std::array<const float*, kGroups> g_in = {
      grads.v_means.data(), grads.v_log_scales.data(), grads.v_quats.data(),
      grads.v_opacity_logits.data(), grads.v_sh_dc.data()};
  const std::array<float, kGroups> lr = {rates.means_m, rates.log_scales, rates.quats,
                                         rates.opacity_logits, rates.sh_dc};
  parallel_for(ex, static_cast<int64_t>(n), [&](int64_t ii) {
    const size_t i = static_cast<size_t>(ii);
    if (active[i] == 0) return;
    const uint32_t t = ++steps_[i];
    const float warm = t < rates.warmup_steps ? static_cast<float>(t) / rates.warmup_steps : 1.0f;
    for (int g = 0; g < kGroups; ++g) {
      const size_t o = kStride[g] * i;
      const float lr_g = kWarmedUp[g] ? warm * lr[g] : lr[g];
      adam_values(params[g] + o, g_in[g] + o, &m_[g][o], &v_[g][o], kStride[g], lr_g, inv_bc1_[t],
                  inv_bc2_[t]);
    }
    float* q = params[2] + 4 * i;
    const float norm = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    if (norm > 0.0f) {
      for (int k = 0; k < 4; ++k) q[k] /= norm;
    } else {
      q[0] = 1.0f;  // degenerate step: back to the identity rotation
    }
  });
}

}  // namespace splatmap
