// Invariant: no two elements of one color share a node, and every element has one color.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <set>

#include "kernels/element_arrays.hpp"

using namespace tendril::kernels;

TEST(ColorElements, ColorsShareNoNode) {
  std::mt19937 rng(7);
  const int n_nodes = 200, n_tets = 3000;
  std::vector<int32_t> tets;
  std::uniform_int_distribution<int> pick(0, n_nodes - 1);
  while (tets.size() < 4 * std::size_t(n_tets)) {
    std::set<int> s;
    while (s.size() < 4) s.insert(pick(rng));
    tets.insert(tets.end(), s.begin(), s.end());
  }
  const ElementColoring c = color_elements(n_nodes, tets.data(), n_tets);
  ASSERT_EQ(int(c.order.size()), n_tets);
  std::vector<int32_t> sorted = c.order;
  std::sort(sorted.begin(), sorted.end());
  for (int e = 0; e < n_tets; ++e) ASSERT_EQ(sorted[e], e);
  for (int col = 0; col < c.n_colors(); ++col) {
    std::vector<char> seen(n_nodes, 0);
    for (int k = c.offsets[col]; k < c.offsets[col + 1]; ++k)
      for (int i = 0; i < 4; ++i) {
        const int n = tets[4 * c.order[k] + i];
        EXPECT_FALSE(seen[n]) << "color " << col << " node " << n;
        seen[n] = 1;
      }
  }
  EXPECT_GT(c.n_colors(), 64);  // random connectivity forces more than one 64-color band
}
