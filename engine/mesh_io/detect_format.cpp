#include <cstdio>
#include <filesystem>
#include <memory>

#include "engine/mesh_io/detail.hpp"

namespace tendril {

namespace mesh_io_detail {

namespace {
std::string_view skip_blank(std::string_view s) {
  std::size_t i = 0;
  if (s.substr(0, 3) == "\xEF\xBB\xBF") i = 3;
  while (i < s.size() && (s[i] == ' ' || s[i] == '\t' || s[i] == '\r' || s[i] == '\n')) ++i;
  return s.substr(i);
}

bool starts_with_word(std::string_view s, std::string_view w) {
  return s.size() >= w.size() && iequals(s.substr(0, w.size()), w) &&
         (s.size() == w.size() || s[w.size()] == ' ' || s[w.size()] == '\t' || s[w.size()] == '\r' ||
          s[w.size()] == '\n');
}

bool printable_text(std::string_view s) {
  for (unsigned char ch : s) {
    if (ch < 9 || (ch > 13 && ch < 32) || ch == 127) return false;
  }
  return true;
}

// "solid name" followed by "facet" or "endsolid" as the next word.
bool ascii_stl_start(std::string_view s) {
  if (!starts_with_word(s, "solid")) return false;
  std::size_t nl = s.find('\n');
  if (nl == std::string_view::npos) return false;
  std::string_view rest = skip_blank(s.substr(nl + 1));
  return starts_with_word(rest, "facet") || starts_with_word(rest, "endsolid");
}
}  // namespace

MeshFormat detect_format(std::string_view head, std::uint64_t file_size) {
  if (file_size >= 84 && head.size() >= 84) {
    std::uint32_t n = load<std::uint32_t>(head.data() + 80, false);
    bool size_ok = file_size == 84 + 50 * static_cast<std::uint64_t>(n);
    if (size_ok && !(printable_text(head) && ascii_stl_start(head))) return MeshFormat::StlBinary;
  }
  std::string_view s = skip_blank(head);
  if (s.starts_with("$MeshFormat")) return MeshFormat::GmshMsh;
  if (s.starts_with("# vtk DataFile") || s.starts_with("# vtk datafile")) return MeshFormat::VtkLegacy;
  if (s.starts_with("<") && s.find("<VTKFile") != std::string_view::npos) return MeshFormat::VtkXml;
  // GiD may put comment lines first.
  std::string_view g = s;
  while (g.starts_with("#")) {
    std::size_t nl = g.find('\n');
    if (nl == std::string_view::npos) break;
    g = skip_blank(g.substr(nl + 1));
  }
  if (starts_with_word(g, "MESH")) {
    std::string_view first = g.substr(0, g.find('\n'));
    for (std::size_t i = 0; i + 9 <= first.size(); ++i) {
      if (iequals(first.substr(i, 9), "dimension")) return MeshFormat::GiD;
    }
  }
  if (ascii_stl_start(s)) return MeshFormat::StlAscii;
  return MeshFormat::Unknown;
}

}  // namespace mesh_io_detail

MeshFormat detect_mesh_format(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) throw InputError(path + ": is a directory, not a mesh file");
  std::unique_ptr<std::FILE, int (*)(std::FILE*)> f(std::fopen(path.c_str(), "rb"), &std::fclose);
  if (!f) throw InputError(path + ": cannot open file");
  std::string head(4096, '\0');
  head.resize(std::fread(head.data(), 1, head.size(), f.get()));
  std::uintmax_t size = std::filesystem::file_size(path, ec);
  if (ec) throw InputError(path + ": cannot read file");
  return mesh_io_detail::detect_format(head, size);
}

}  // namespace tendril
