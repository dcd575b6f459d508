#pragma once
// Resolving scene selectors against a placed mesh.
#include <cstdint>
#include <vector>

#include "engine/scene/scene_def.hpp"

namespace tendril {

/// Nodes chosen by a selector (sorted, unique). InputError naming sel.where when none is.
std::vector<int32_t> select_nodes(const Selector& sel, const std::vector<double>& rest,
                                  const std::vector<int32_t>& tets, const std::vector<int32_t>& region);

/// Elements chosen by a selector (a box or sphere contains the centroid; a region tag matches).
std::vector<int32_t> select_elements(const Selector& sel, const std::vector<double>& rest,
                                     const std::vector<int32_t>& tets, const std::vector<int32_t>& region);

}  // namespace tendril
