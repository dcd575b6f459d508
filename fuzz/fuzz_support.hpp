#pragma once
// Shared by the mesh reader fuzz targets. A reader's one documented failure is InputError
// (engine/mesh_io/read_mesh.hpp): it is caught and the input counts as rejected. Anything else
// is a finding: another exception escapes the target (libFuzzer: "deadly signal" after
// std::terminate), a crash, a hang (-timeout), a sanitizer report, or a returned mesh that
// breaks the readers' contract (checked here; abort naming the broken condition).
// TENDRIL_FUZZ_VERBOSE=1 prints each input's InputError, to see why a seed is rejected.
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <string_view>
#include <vector>

#include "engine/error.hpp"
#include "engine/mesh_io/detail.hpp"
#include "engine/mesh_io/read_mesh.hpp"

namespace tendril::fuzz {

inline const std::string kPath = "fuzz-input";

[[noreturn]] inline void contract_broken(const char* what) {
  std::fprintf(stderr, "fuzz: the reader returned a mesh that breaks its contract: %s\n", what);
  std::abort();
}

#define TENDRIL_FUZZ_REQUIRE(cond) \
  do { if (!(cond)) ::tendril::fuzz::contract_broken(#cond); } while (0)

inline void rejected(const InputError& e) {
  static const bool verbose = std::getenv("TENDRIL_FUZZ_VERBOSE") != nullptr;
  if (verbose) std::fprintf(stderr, "InputError: %s\n", e.what());
  // the message names the file ("<file>:<line>: " or "<file>: ")
  TENDRIL_FUZZ_REQUIRE(std::string_view(e.what()).starts_with(kPath + ":"));
}

inline bool indices_in_range(const std::vector<std::int32_t>& idx, std::size_t n) {
  for (std::int32_t i : idx)
    if (i < 0 || static_cast<std::size_t>(i) >= n) return false;
  return true;
}

inline bool all_finite(const std::vector<double>& v) {
  for (double x : v)
    if (!std::isfinite(x)) return false;
  return true;
}

/// The input as the readers see it; false for what read_tet_mesh and read_stl reject before any
/// reader runs (a blank file). Runs the format sniffing too.
inline bool as_file(const std::uint8_t* data, std::size_t size, std::string_view& out) {
  out = std::string_view(reinterpret_cast<const char*>(data), size);
  (void)mesh_io_detail::detect_format(out.substr(0, 4096), size);
  return out.find_first_not_of(" \t\r\n") != std::string_view::npos;
}

/// Checks a volume mesh a reader returned, then runs orient_tets on it (InputError allowed).
inline void check_tet_mesh(TetMesh& m) {
  TENDRIL_FUZZ_REQUIRE(m.nodes.size() % 3 == 0);
  TENDRIL_FUZZ_REQUIRE(m.tets.size() % 4 == 0);
  TENDRIL_FUZZ_REQUIRE(m.region.size() == m.n_tets());
  TENDRIL_FUZZ_REQUIRE(indices_in_range(m.tets, m.n_nodes()));
  TENDRIL_FUZZ_REQUIRE(m.triangles.size() % 3 == 0);
  TENDRIL_FUZZ_REQUIRE(m.triangle_region.size() == m.n_triangles());
  TENDRIL_FUZZ_REQUIRE(indices_in_range(m.triangles, m.n_nodes()));
  TENDRIL_FUZZ_REQUIRE(all_finite(m.nodes));
  if (m.n_tets() == 0) return;  // read_tet_mesh rejects it
  m.source = kPath;
  try {
    orient_tets(m);
  } catch (const InputError& e) {
    rejected(e);
  }
}

inline void check_surface(const TriSurface& s) {
  TENDRIL_FUZZ_REQUIRE(s.vertices.size() % 3 == 0);
  TENDRIL_FUZZ_REQUIRE(s.triangles.size() % 3 == 0);
  TENDRIL_FUZZ_REQUIRE(indices_in_range(s.triangles, s.n_vertices()));
  TENDRIL_FUZZ_REQUIRE(all_finite(s.vertices));
}

/// One input through a volume mesh reader (mesh_io_detail::read_msh and the like), from memory.
template <class Reader>
int fuzz_tet_reader(Reader read, const std::uint8_t* data, std::size_t size) {
  std::string_view bytes;
  if (!as_file(data, size, bytes)) return 0;
  try {
    TetMesh m = read(kPath, bytes);
    check_tet_mesh(m);
  } catch (const InputError& e) {
    rejected(e);
  }
  return 0;
}

}  // namespace tendril::fuzz
