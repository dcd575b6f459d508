// The engine's headers form an acyclic graph, and the three cycles issue 11 named stay gone:
// the State does not include the stages that update it, the mesh generators do not include the
// scene definition that names them, and the Model does not include the constraint functions
// that read it (only their data). Reference: the include lines of the source tree itself.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <regex>
#include <set>
#include <string>

#include "support/test_support.hpp"

namespace fs = std::filesystem;

namespace {

// header (path relative to the source root) -> the project headers it includes
std::map<std::string, std::set<std::string>> include_graph() {
  std::map<std::string, std::set<std::string>> g;
  const fs::path root = tendril::test::source_path("");
  const std::regex include(R"(^\s*#\s*include\s+\"((engine|kernels|solvers)/[^\"]+)\")");
  for (const char* dir : {"engine", "kernels", "solvers"})
    for (const auto& e : fs::recursive_directory_iterator(root / dir)) {
      if (e.path().extension() != ".hpp") continue;
      const std::string name = fs::relative(e.path(), root).generic_string();
      auto& out = g[name];
      std::ifstream in(e.path());
      std::string line;
      std::smatch m;
      while (std::getline(in, line))
        if (std::regex_search(line, m, include)) out.insert(m[1]);
    }
  return g;
}

}  // namespace

TEST(IncludeGraph, EngineHeadersHaveNoCycle) {
  const auto g = include_graph();
  ASSERT_GT(g.size(), 40u);  // the scan found the headers
  std::map<std::string, int> state;  // 1 on the stack, 2 done
  std::vector<std::string> stack;
  std::string cycle;
  std::function<void(const std::string&)> visit = [&](const std::string& h) {
    state[h] = 1;
    stack.push_back(h);
    const auto it = g.find(h);
    if (it != g.end())
      for (const std::string& n : it->second) {
        if (!cycle.empty()) break;
        if (state[n] == 1) {
          for (auto s = std::find(stack.begin(), stack.end(), n); s != stack.end(); ++s) cycle += *s + " -> ";
          cycle += n;
        } else if (state[n] == 0) {
          visit(n);
        }
      }
    stack.pop_back();
    state[h] = 2;
  };
  for (const auto& [h, _] : g)
    if (state[h] == 0 && cycle.empty()) visit(h);
  EXPECT_TRUE(cycle.empty()) << "include cycle: " << cycle;
}

TEST(IncludeGraph, TheNamedCyclesStayGone) {
  const auto g = include_graph();
  EXPECT_FALSE(g.at("engine/state.hpp").count("engine/step/stages.hpp"));
  EXPECT_FALSE(g.at("engine/model.hpp").count("engine/constraints/constraints.hpp"));
  for (const auto& [h, inc] : g)
    if (h.rfind("engine/mesh_gen/", 0) == 0)
      for (const std::string& i : inc) EXPECT_NE(i.rfind("engine/scene/", 0), 0u) << h << " includes " << i;
}
