// libFuzzer target: YAML scene loading (load_scene). Each input is written as scene.yaml into a
// temporary folder that also holds mesh.msh and surface.stl (copies of small bundled files), the
// names the seed corpus's scenes refer to (fuzz/make_corpus.sh rewrites their mesh and surface
// keys). load_scene's one documented failure is InputError naming the scene file; anything else
// (a YAML::Exception escaping, another exception, a crash, a hang, a sanitizer report) is a finding.
// TENDRIL_FUZZ_VERBOSE=1 prints each input's InputError.
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>

#include "engine/error.hpp"
#include "engine/scene/scene_def.hpp"

namespace {

namespace fs = std::filesystem;

fs::path g_dir;
std::string g_scene;

void remove_dir() {
  std::error_code ec;
  fs::remove_all(g_dir, ec);
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  std::string tmpl = (fs::temp_directory_path() / "tendril-fuzz-scene-XXXXXX").string();
  if (!mkdtemp(tmpl.data())) {
    std::perror("fuzz_scene: mkdtemp");
    std::abort();
  }
  g_dir = tmpl;
  std::atexit(remove_dir);
  const fs::path data = fs::path(TENDRIL_SOURCE_DIR) / "tests" / "data" / "mesh_io";
  fs::copy_file(data / "two_tets_v22.msh", g_dir / "mesh.msh");
  fs::copy_file(data / "two_tets_ascii.stl", g_dir / "surface.stl");
  g_scene = (g_dir / "scene.yaml").string();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  {
    std::ofstream out(g_scene, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
    if (!out) std::abort();
  }
  try {
    (void)tendril::load_scene(g_scene);
  } catch (const tendril::InputError& e) {
    static const bool verbose = std::getenv("TENDRIL_FUZZ_VERBOSE") != nullptr;
    if (verbose) std::fprintf(stderr, "InputError: %s\n", e.what());
    if (!std::string_view(e.what()).starts_with(g_scene + ":")) {
      std::fprintf(stderr, "fuzz: the InputError does not name the scene file: %s\n", e.what());
      std::abort();
    }
  }
  return 0;
}
