#include <algorithm>
#include <cstdint>

#include "kernels/element_arrays.hpp"

namespace tendril::kernels {

ElementColoring color_elements(int32_t n_nodes, const int32_t* tets, int32_t n_tets, int32_t block_size) {
  block_size = std::max(block_size, 1);
  const int32_t n_blocks = (n_tets + block_size - 1) / block_size;
  ElementColoring out;
  out.block_begin.resize(n_blocks + 1);
  for (int32_t b = 0; b <= n_blocks; ++b) out.block_begin[b] = std::min(n_tets, b * block_size);

  // node -> blocks touching it (CSR, ascending, unique)
  std::vector<int32_t> node_ptr(n_nodes + 1, 0), last(n_nodes, -1);
  for (int32_t b = 0; b < n_blocks; ++b)
    for (int32_t k = 4 * out.block_begin[b]; k < 4 * out.block_begin[b + 1]; ++k)
      if (last[tets[k]] != b) last[tets[k]] = b, ++node_ptr[tets[k] + 1];
  for (int32_t n = 0; n < n_nodes; ++n) node_ptr[n + 1] += node_ptr[n];
  std::vector<int32_t> node_blocks(node_ptr[n_nodes]), fill(node_ptr.begin(), node_ptr.end() - 1);
  std::fill(last.begin(), last.end(), -1);
  for (int32_t b = 0; b < n_blocks; ++b)
    for (int32_t k = 4 * out.block_begin[b]; k < 4 * out.block_begin[b + 1]; ++k)
      if (last[tets[k]] != b) last[tets[k]] = b, node_blocks[fill[tets[k]]++] = b;

  std::vector<int32_t> color(n_blocks, -1), forbidden_by;  // forbidden_by[c] == b: color c taken near b
  int32_t n_colors = 0;
  for (int32_t b = 0; b < n_blocks; ++b) {
    for (int32_t k = 4 * out.block_begin[b]; k < 4 * out.block_begin[b + 1]; ++k)
      for (int32_t p = node_ptr[tets[k]]; p < node_ptr[tets[k] + 1]; ++p) {
        const int32_t c = color[node_blocks[p]];
        if (c >= 0) forbidden_by[c] = b;
      }
    int32_t c = 0;
    while (c < n_colors && forbidden_by[c] == b) ++c;
    if (c == n_colors) {
      ++n_colors;
      forbidden_by.push_back(-1);
    }
    color[b] = c;
  }
  out.color_offsets.assign(n_colors + 1, 0);
  for (int32_t b = 0; b < n_blocks; ++b) ++out.color_offsets[color[b] + 1];
  for (int32_t c = 0; c < n_colors; ++c) out.color_offsets[c + 1] += out.color_offsets[c];
  out.blocks.resize(n_blocks);
  std::vector<int32_t> next(out.color_offsets.begin(), out.color_offsets.end() - 1);
  for (int32_t b = 0; b < n_blocks; ++b) out.blocks[next[color[b]]++] = b;
  return out;
}

}  // namespace tendril::kernels
