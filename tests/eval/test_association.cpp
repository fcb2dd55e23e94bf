#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <utility>
#include <vector>

#include "core/eval/association.hpp"

namespace splatmap {
namespace {

using IndexPairs = std::vector<std::pair<size_t, size_t>>;  // (ref_index, est_index)

Trajectory stamps(const std::vector<double>& t_s) {
  Trajectory out;
  for (double t : t_s) out.push_back({t, SE3()});
  return out;
}

IndexPairs associate(const std::vector<double>& ref_s, const std::vector<double>& est_s,
                     double max_diff_s) {
  IndexPairs out;
  for (const AssociatedPair& p : associate_by_time(stamps(ref_s), stamps(est_s), max_diff_s)) {
    out.emplace_back(p.ref_index, p.est_index);
  }
  return out;
}

TEST(Association, KeepsPairsUpToTheToleranceInclusive) {
  // 0.25 is exact in binary, so |dt| == max_diff_s is tested exactly.
  const IndexPairs got = associate({0, 1, 2, 3, 4, 5}, {0.25, 1.2500001, 2.0, 3.2, 3.75}, 0.25);
  EXPECT_EQ(got, (IndexPairs{{0, 0}, {2, 2}, {3, 3}, {4, 4}}));
  EXPECT_TRUE(associate({0, 1, 2}, {10, 11}, 0.25).empty());
}

TEST(Association, IteratesTheShorterTrajectory) {
  // Reference longer: every estimate stamp is matched, reference pose 1 twice.
  EXPECT_EQ(associate({0, 0.1, 0.2, 0.3}, {0.1, 0.11, 0.29}, 0.05),
            (IndexPairs{{1, 0}, {1, 1}, {3, 2}}));
  // Estimate longer: the same, with the roles swapped.
  EXPECT_EQ(associate({0.1, 0.11, 0.29}, {0, 0.1, 0.2, 0.3}, 0.05),
            (IndexPairs{{0, 1}, {1, 1}, {2, 3}}));
}

TEST(Association, EqualLengthsIterateTheEstimateLikeEvo) {
  // Iterating the reference would give {(0,0), (1,1)}.
  EXPECT_EQ(associate({0.0, 0.01}, {0.0, 0.001}, 0.02), (IndexPairs{{0, 0}, {0, 1}}));
}

TEST(Association, TiesTakeTheFirstNearestStamp) {
  EXPECT_EQ(associate({0.25, 0.75}, {0.5}, 1.0), (IndexPairs{{0, 0}}));       // sorted
  EXPECT_EQ(associate({0.75, 0.25, 2.0}, {0.5}, 1.0), (IndexPairs{{0, 0}}));  // unsorted
  EXPECT_EQ(associate({0.25, 0.25, 0.75, 1.0}, {0.5, 0.25}, 1.0),             // duplicates
            (IndexPairs{{0, 0}, {0, 1}}));
}

TEST(Association, SortedSearchMatchesBruteForceArgmin) {
  std::mt19937 rng(7);
  // Gaps and stamps on a 1/8 s grid produce exact ties and duplicate stamps.
  std::uniform_int_distribution<int> gap_eighths(0, 4);
  std::uniform_int_distribution<int> stamp_eighths(-20, 900);
  std::vector<double> ref_s{0.0};
  for (int i = 0; i < 400; ++i) ref_s.push_back(ref_s.back() + gap_eighths(rng) / 8.0);
  std::vector<double> est_s;
  for (int i = 0; i < 150; ++i) est_s.push_back(stamp_eighths(rng) / 8.0 + 0.01 * (i % 3));
  const IndexPairs got = associate(ref_s, est_s, 1e9);
  ASSERT_EQ(got.size(), est_s.size());
  for (const auto& [r, e] : got) {
    size_t best = 0;
    for (size_t k = 1; k < ref_s.size(); ++k) {
      if (std::abs(ref_s[k] - est_s[e]) < std::abs(ref_s[best] - est_s[e])) best = k;
    }
    EXPECT_EQ(r, best) << "estimate stamp " << est_s[e];
  }
}

}  // namespace
}  // namespace splatmap
