#include "core/eval/error_stats.hpp"

#include <algorithm>
#include <cmath>

#include "core/common/check.hpp"

namespace splatmap {

ErrorStats compute_error_stats(std::vector<double> errors) {
  SPLATMAP_CHECK(!errors.empty(), "compute_error_stats needs at least one error");
  const size_t n = errors.size();
  std::sort(errors.begin(), errors.end());
  double sum = 0.0;
  double sum_sq = 0.0;
  for (double e : errors) {
    sum += e;
    sum_sq += e * e;
  }
  ErrorStats s;
  s.count = n;
  s.mean = sum / static_cast<double>(n);
  s.rmse = std::sqrt(sum_sq / static_cast<double>(n));
  s.min = errors.front();
  s.max = errors.back();
  s.median = n % 2 == 1 ? errors[n / 2] : 0.5 * (errors[n / 2 - 1] + errors[n / 2]);
  double sum_dev_sq = 0.0;
  for (double e : errors) sum_dev_sq += (e - s.mean) * (e - s.mean);
  s.std = std::sqrt(sum_dev_sq / static_cast<double>(n));
  return s;
}

}  // namespace splatmap
