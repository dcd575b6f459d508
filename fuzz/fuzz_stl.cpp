// libFuzzer target: the STL readers, ASCII and binary, from memory (see fuzz_support.hpp). Both
// run on every input; read_stl picks one by content (binary when the size is 84 + 50 n).
#include "fuzz_support.hpp"

namespace {
template <class Reader>
void read_with(Reader read, std::string_view bytes) {
  try {
    tendril::fuzz::check_surface(read(tendril::fuzz::kPath, bytes));
  } catch (const tendril::InputError& e) {
    tendril::fuzz::rejected(e);
  }
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::string_view bytes;
  if (!tendril::fuzz::as_file(data, size, bytes)) return 0;
  read_with(tendril::mesh_io_detail::read_stl_ascii, bytes);
  read_with(tendril::mesh_io_detail::read_stl_binary, bytes);
  return 0;
}
