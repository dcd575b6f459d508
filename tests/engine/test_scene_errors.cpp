// Scene files that once escaped load_scene's InputError (found by fuzz/fuzz_scene): each must
// give an InputError naming the file and line, which the command line turns into exit code 1,
// never another exception (exit code 4, "internal error").
#include <gtest/gtest.h>

#include <fstream>
#include <iterator>

#include "engine/error.hpp"
#include "engine/scene/scene_def.hpp"
#include "support/test_support.hpp"

namespace tendril {
namespace {

// The InputError message load_scene gives for text, or "" when it gives none.
std::string scene_error(const std::string& text) {
  const auto dir = test::temp_dir("scene-errors");
  test::write_text(dir / "box.msh", "");  // load_scene only checks that the mesh exists
  const std::string path = test::write_text(dir / "scene.yaml", text);
  std::string msg;
  try {
    load_scene(path);
  } catch (const InputError& e) {
    msg = e.what();
    EXPECT_EQ(msg.rfind(path + ":", 0), 0u) << msg;
    msg = msg.substr(path.size());
  }
  std::filesystem::remove_all(dir);
  return msg;
}

// A list or a mapping as a key (YAML's `? key`) threw YAML::TypedBadConversion.
TEST(SceneErrors, KeyThatIsNotAName) {
  EXPECT_EQ(scene_error("mesh: box.msh\n? [a, b]\n: 1\n"), ":2: : a key must be a name, not a list or a mapping");
  EXPECT_EQ(scene_error("mesh: box.msh\nmaterial: {? {a: 1} : 2}\n"),
            ":2: material: a key must be a name, not a list or a mapping");
  EXPECT_EQ(scene_error("mesh: {generator: bellows, ? [a] : 1}\n"), ":1: mesh: a key must be a name, not a list or a mapping");
  // a null key is an unknown key named "null", as before
  EXPECT_EQ(scene_error("mesh: box.msh\n~: 1\n"), ":2: null: unknown key (see docs/scene-format.md)");
}

// yaml-cpp's LoadAll (used for a while to find a second document) looped forever on this input
// (fuzz_scene, a mutated Finger scene): the scene loader must answer at once.
TEST(SceneErrors, MalformedSceneThatHungYamlLoadAll) {
  std::ifstream in(test::source_path("tests/data/scene_errors/loadall_hang.yaml"), std::ios::binary);
  const std::string text((std::istreambuf_iterator<char>(in)), {});
  ASSERT_GT(text.size(), 100u);
  EXPECT_EQ(scene_error(text), ": a scene file is a YAML mapping of keys");
}

// Document markers: a leading '---' is fine, a second document or content after '...' is not.
TEST(SceneErrors, SecondDocumentIsRefused) {
  const std::string leading = scene_error("---\nmesh: nope.msh\n");
  EXPECT_EQ(leading.rfind(":2: mesh: mesh file not found", 0), 0u) << leading;
  EXPECT_EQ(scene_error("mesh: box.msh\n---\nmesh: box.msh\n"), ":2: a second YAML document ('---'): a scene file holds one");
  EXPECT_EQ(scene_error("mesh: box.msh\n...\nmore: 1\n"), ":3: content after the end of the YAML document ('...')");
  EXPECT_EQ(scene_error(""), ": the scene file is empty");
}

// A "billion laughs" file: nine levels of ten aliases each expand to 10^9 nodes when walked.
// Refused at once (the walk is bounded), with the file named.
TEST(SceneErrors, AliasBombIsRefused) {
  std::string text = "a0: &a0 [x, x, x, x, x, x, x, x, x, x]\n";
  for (int k = 1; k <= 9; ++k) {
    std::string p = "*a";
    p += std::to_string(k - 1);
    ((((text += 'a') += std::to_string(k)) += ": &a") += std::to_string(k)) += " [";
    text += p;
    for (int r = 1; r < 10; ++r) (text += ", ") += p;
    text += "]\n";
  }
  text += "mesh: box.msh\n";
  EXPECT_EQ(scene_error(text), ": more than 1,000,000 YAML nodes once aliases are expanded (an alias bomb?)");
}

}  // namespace
}  // namespace tendril
