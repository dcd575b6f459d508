// libFuzzer target: the Gmsh .msh 2.2 and 4.1, ASCII and binary reader, from memory (see fuzz_support.hpp).
#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return tendril::fuzz::fuzz_tet_reader(tendril::mesh_io_detail::read_msh, data, size);
}
