#pragma once
// Buffers reused across frames. std::vector::assign reallocates to exactly the new size when it
// outgrows the capacity, so a buffer sized by a growing map would allocate after every map
// update; these grow the capacity geometrically instead (like resize and push_back), so a map
// that grows allocates O(log n) times and one at its cap never does.

#include <algorithm>
#include <cstddef>
#include <iterator>
#include <vector>

namespace splatmap {

/// Capacity for at least n elements, doubling.
template <class T>
void reserve_geometric(std::vector<T>& v, size_t n) {
  if (n > v.capacity()) v.reserve(std::max(n, 2 * v.capacity()));
}

/// v = n copies of value.
template <class T>
void assign_fill(std::vector<T>& v, size_t n, const T& value) {
  reserve_geometric(v, n);
  v.assign(n, value);
}

/// v = [first, last).
template <class T, class It>
void assign_range(std::vector<T>& v, It first, It last) {
  reserve_geometric(v, static_cast<size_t>(std::distance(first, last)));
  v.assign(first, last);
}

}  // namespace splatmap
