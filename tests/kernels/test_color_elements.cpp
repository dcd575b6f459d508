// Invariant: no two blocks of one color share a node, and every element is in one block.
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
  for (int block : {1, 7, 128}) {
    const ElementColoring c = color_elements(n_nodes, tets.data(), n_tets, block);
    std::vector<int> seen_block(c.n_blocks(), 0);
    for (int b : c.blocks) ++seen_block[b];
    for (int b = 0; b < c.n_blocks(); ++b) ASSERT_EQ(seen_block[b], 1);
    ASSERT_EQ(c.block_begin.back(), n_tets);
    for (int col = 0; col < c.n_colors(); ++col) {
      std::vector<int> owner(n_nodes, -1);
      for (int k = c.color_offsets[col]; k < c.color_offsets[col + 1]; ++k) {
        const int b = c.blocks[k];
        for (int e = c.block_begin[b]; e < c.block_begin[b + 1]; ++e)
          for (int i = 0; i < 4; ++i) {
            const int n = tets[4 * e + i];
            EXPECT_TRUE(owner[n] == -1 || owner[n] == b) << "color " << col << " node " << n;
            owner[n] = b;
          }
      }
    }
    if (block == 1) {
      EXPECT_GT(c.n_colors(), 64);  // random connectivity needs many colors
    }
  }
}
