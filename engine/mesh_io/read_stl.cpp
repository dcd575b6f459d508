// STL surfaces, ASCII and binary; bit-identical vertices are merged into one.
#include <array>
#include <cmath>
#include <unordered_map>

#include "engine/mesh_io/detail.hpp"

namespace tendril::mesh_io_detail {

namespace {

struct KeyHash {
  std::size_t operator()(const std::array<std::uint64_t, 3>& k) const {
    std::uint64_t h = k[0] * 0x9E3779B97F4A7C15ull;
    h ^= k[1] + 0x9E3779B97F4A7C15ull + (h << 6) + (h >> 2);
    h ^= k[2] + 0x9E3779B97F4A7C15ull + (h << 6) + (h >> 2);
    return static_cast<std::size_t>(h);
  }
};

class VertexMerger {
 public:
  explicit VertexMerger(TriSurface& s) : s_(s) {}
  // -0.0 is folded into +0.0 so that a sign bit alone does not split a vertex.
  void add(double x, double y, double z) {
    double v[3] = {x == 0.0 ? 0.0 : x, y == 0.0 ? 0.0 : y, z == 0.0 ? 0.0 : z};
    std::array<std::uint64_t, 3> key;
    std::memcpy(key.data(), v, sizeof v);
    auto [it, fresh] = map_.emplace(key, static_cast<std::int32_t>(s_.n_vertices()));
    if (fresh) s_.vertices.insert(s_.vertices.end(), v, v + 3);
    s_.triangles.push_back(it->second);
  }

 private:
  TriSurface& s_;
  std::unordered_map<std::array<std::uint64_t, 3>, std::int32_t, KeyHash> map_;
};

}  // namespace

TriSurface read_stl_binary(const std::string& path, std::string_view data) {
  Cursor c(data, path);
  if (data.size() < 84) c.fail_at(0, "binary STL shorter than its 84-byte header");
  std::uint32_t n = load<std::uint32_t>(data.data() + 80, false);
  if (data.size() != 84 + 50 * static_cast<std::uint64_t>(n)) {
    c.fail_at(0, "binary STL of " + std::to_string(data.size()) + " bytes cannot hold the " + std::to_string(n) +
                     " triangles its header announces");
  }
  TriSurface s;
  s.triangles.reserve(3 * static_cast<std::size_t>(n));
  VertexMerger merge(s);
  for (std::uint32_t t = 0; t < n; ++t) {
    const char* p = data.data() + 84 + 50 * static_cast<std::size_t>(t) + 12;
    for (int v = 0; v < 3; ++v) {
      float x = load<float>(p + 12 * v, false), y = load<float>(p + 12 * v + 4, false), z = load<float>(p + 12 * v + 8, false);
      if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z)) {
        c.fail_binary(0, "STL triangle", 84 + 50 * static_cast<std::size_t>(t), "non-finite vertex in triangle " + std::to_string(t));
      }
      merge.add(x, y, z);
    }
  }
  return s;
}

TriSurface read_stl_ascii(const std::string& path, std::string_view data) {
  Cursor c(data, path);
  TriSurface s;
  VertexMerger merge(s);
  bool in_solid = false;
  while (true) {
    std::string_view t = c.token();
    if (t.empty()) {
      if (in_solid) c.fail_at(c.pos(), "missing 'endsolid'");
      break;
    }
    if (!in_solid) {
      if (!iequals(t, "solid")) c.fail("expected 'solid', found '" + std::string(t.substr(0, 40)) + "'");
      c.skip_line();
      in_solid = true;
    } else if (iequals(t, "endsolid")) {
      c.skip_line();
      in_solid = false;
    } else if (iequals(t, "facet")) {
      c.expect_word("normal");
      for (int k = 0; k < 3; ++k) c.read_double("normal component");
      c.expect_word("outer");
      c.expect_word("loop");
      for (int v = 0; v < 3; ++v) {
        c.expect_word("vertex");
        double x = c.read_double("vertex x"), y = c.read_double("vertex y"), z = c.read_double("vertex z");
        merge.add(x, y, z);
      }
      c.expect_word("endloop");
      c.expect_word("endfacet");
    } else {
      c.fail("expected 'facet' or 'endsolid', found '" + std::string(t.substr(0, 40)) + "'");
    }
  }
  return s;
}

}  // namespace tendril::mesh_io_detail
