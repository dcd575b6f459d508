#include "kernels/element_arrays.hpp"

#include <algorithm>
#include <cstdint>

namespace tendril::kernels {

ElementColoring color_elements(int32_t n_nodes, const int32_t* tets, int32_t n_tets) {
  // node_colors[n] is a 64-bit mask of the colors already touching node n per 64-color band.
  std::vector<int32_t> color(n_tets, -1);
  int32_t n_colors = 0;
  for (int32_t band = 0;; band += 64) {
    std::vector<uint64_t> used(n_nodes, 0);
    bool any_left = false;
    for (int32_t e = 0; e < n_tets; ++e) {
      if (color[e] >= 0) continue;
      const int32_t* t = tets + 4 * e;
      const uint64_t mask = used[t[0]] | used[t[1]] | used[t[2]] | used[t[3]];
      if (mask == ~uint64_t(0)) {
        any_left = true;
        continue;
      }
      const int c = __builtin_ctzll(~mask);
      color[e] = band + c;
      n_colors = std::max(n_colors, band + c + 1);
      for (int k = 0; k < 4; ++k) used[t[k]] |= uint64_t(1) << c;
    }
    if (!any_left) break;
  }
  ElementColoring out;
  out.offsets.assign(n_colors + 1, 0);
  for (int32_t e = 0; e < n_tets; ++e) ++out.offsets[color[e] + 1];
  for (int32_t c = 0; c < n_colors; ++c) out.offsets[c + 1] += out.offsets[c];
  out.order.resize(n_tets);
  std::vector<int32_t> next(out.offsets.begin(), out.offsets.end() - 1);
  for (int32_t e = 0; e < n_tets; ++e) out.order[next[color[e]]++] = e;
  return out;
}

}  // namespace tendril::kernels
