// MapperConfig::validate(): every field with its bound, prefix "mapping.".
#include <cmath>
#include <string>

#include "core/mapping/map_budget.hpp"
#include "core/mapping/mapper.hpp"

namespace splatmap {
namespace {

Error bad(const std::string& field, const std::string& bound, double value) {
  return Error{ErrorCode::kInvalidArgument,
               "mapping." + field + " must be " + bound + ", got " + std::to_string(value)};
}

bool finite_non_negative(double x) { return std::isfinite(x) && x >= 0.0; }
bool finite_positive(double x) { return std::isfinite(x) && x > 0.0; }

Status validate_optimisation(const MapperConfig& c) {
  if (c.window_size < 1) return bad("window_size", ">= 1", c.window_size);
  if (c.max_iterations < 0) return bad("max_iterations", ">= 0", c.max_iterations);
  if (std::isnan(c.budget_ms)) return bad("budget_ms", "a number", c.budget_ms);
  if (!finite_non_negative(c.final_refine_per_keyframe)) {
    return bad("final_refine_per_keyframe", "finite and >= 0", c.final_refine_per_keyframe);
  }
  if (std::isnan(c.final_refine_budget_ms)) {
    return bad("final_refine_budget_ms", "a number", c.final_refine_budget_ms);
  }
  if (c.pixel_stride < 1) return bad("pixel_stride", ">= 1", c.pixel_stride);
  if (c.lr_warmup_steps < 0) return bad("lr_warmup_steps", ">= 0", c.lr_warmup_steps);
  const struct {
    const char* name;
    double value;
  } non_negative[] = {{"color_weight", c.color_weight},
                      {"depth_weight", c.depth_weight},
                      {"isotropy_weight", c.isotropy_weight},
                      {"lr_means_m", c.lr_means_m},
                      {"lr_log_scales", c.lr_log_scales},
                      {"lr_quats", c.lr_quats},
                      {"lr_opacity_logits", c.lr_opacity_logits},
                      {"lr_sh_dc", c.lr_sh_dc},
                      {"lr_pose_m", c.lr_pose_m},
                      {"lr_pose_rad", c.lr_pose_rad}};
  for (const auto& f : non_negative) {
    if (!finite_non_negative(f.value)) return bad(f.name, "finite and >= 0", f.value);
  }
  return std::nullopt;
}

Status validate_expansion_and_deletion(const MapperConfig& c) {
  if (c.seed_pixel_stride < 1) return bad("seed_pixel_stride", ">= 1", c.seed_pixel_stride);
  if (!finite_positive(c.seed_scale_factor)) {
    return bad("seed_scale_factor", "finite and > 0", c.seed_scale_factor);
  }
  if (!(c.seed_thickness_ratio > 0.0 && c.seed_thickness_ratio <= 1.0)) {
    return bad("seed_thickness_ratio", "in (0, 1]", c.seed_thickness_ratio);
  }
  if (!finite_non_negative(c.seed_smoothing_inv_m)) {
    return bad("seed_smoothing_inv_m", "finite and >= 0", c.seed_smoothing_inv_m);
  }
  if (!(c.seed_opacity > 0.0 && c.seed_opacity < 1.0)) {
    return bad("seed_opacity", "in (0, 1)", c.seed_opacity);
  }
  if (!(c.expand_min_alpha >= 0.0 && c.expand_min_alpha <= 1.0)) {
    return bad("expand_min_alpha", "in [0, 1]", c.expand_min_alpha);
  }
  if (!finite_positive(c.expand_depth_error_m)) {
    return bad("expand_depth_error_m", "finite and > 0", c.expand_depth_error_m);
  }
  if (!finite_non_negative(c.expand_color_error)) {
    return bad("expand_color_error", "finite and >= 0", c.expand_color_error);
  }
  if (!(c.prune_min_opacity >= 0.0 && c.prune_min_opacity < c.seed_opacity)) {
    return bad("prune_min_opacity", "in [0, mapping.seed_opacity)", c.prune_min_opacity);
  }
  if (!finite_positive(c.prune_max_scale_m)) {
    return bad("prune_max_scale_m", "finite and > 0", c.prune_max_scale_m);
  }
  if (!finite_positive(c.prune_free_space_m)) {
    return bad("prune_free_space_m", "finite and > 0", c.prune_free_space_m);
  }
  if (c.prune_free_space_votes < 1) {
    return bad("prune_free_space_votes", ">= 1", c.prune_free_space_votes);
  }
  return std::nullopt;
}

}  // namespace

Status MapBudgetConfig::validate() const {
  const auto field = [](const std::string& f, const std::string& bound, double value) {
    return Error{ErrorCode::kInvalidArgument,
                 "map_budget." + f + " must be " + bound + ", got " + std::to_string(value)};
  };
  if (max_gaussians < 0) return field("max_gaussians", ">= 0", static_cast<double>(max_gaussians));
  if (max_bytes < 0) return field("max_bytes", ">= 0", static_cast<double>(max_bytes));
  if (!(high_water > 0.0 && high_water <= 1.0)) return field("high_water", "in (0, 1]", high_water);
  if (!(low_water > 0.0 && low_water < high_water)) {
    return field("low_water", "in (0, map_budget.high_water)", low_water);
  }
  return std::nullopt;
}

Status MapperConfig::validate() const {
  if (Status s = validate_optimisation(*this)) return s;
  return validate_expansion_and_deletion(*this);
}

}  // namespace splatmap
