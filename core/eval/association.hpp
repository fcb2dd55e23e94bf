#pragma once
// Timestamp association of two trajectories, as evo does it (evo/core/sync.py,
// associate_trajectories with offset 0): the shorter trajectory is iterated; each of its stamps is
// paired with the nearest stamp of the longer one (argmin |dt|, the first index on ties), and the
// pair is kept when |dt| <= max_diff_s. With equal lengths the estimate is iterated (evo's
// `len(traj_2) > len(traj_1)` test is false then). A pose of the longer trajectory may appear in
// several pairs.

#include <cstddef>
#include <vector>

#include "core/trajectory/trajectory.hpp"

namespace splatmap {

/// One associated pose pair: indices into the reference and the estimated trajectory.
struct AssociatedPair {
  size_t ref_index = 0;
  size_t est_index = 0;
};

/// Pairs in the order of the iterated (shorter) trajectory. Neither input needs to be sorted.
std::vector<AssociatedPair> associate_by_time(const Trajectory& reference,
                                              const Trajectory& estimate, double max_diff_s);

}  // namespace splatmap
