// libFuzzer target: the GiD ASCII .gidmsh reader, from memory (see fuzz_support.hpp).
#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return tendril::fuzz::fuzz_tet_reader(tendril::mesh_io_detail::read_gid, data, size);
}
