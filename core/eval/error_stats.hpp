#pragma once
// Summary statistics of a list of non-negative errors, with evo's definitions (numpy: median is
// the mean of the two middle values for an even count; std is the population std, ddof = 0).

#include <cstddef>
#include <vector>

namespace splatmap {

/// Statistics in the unit of the errors they summarise.
struct ErrorStats {
  double rmse = 0.0;  ///< sqrt(mean(e^2))
  double mean = 0.0;
  double median = 0.0;
  double max = 0.0;
  double min = 0.0;
  double std = 0.0;  ///< population standard deviation
  size_t count = 0;  ///< number of errors
};

/// Statistics of `errors`, which must not be empty.
ErrorStats compute_error_stats(std::vector<double> errors);

}  // namespace splatmap
