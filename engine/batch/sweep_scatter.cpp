#include "engine/batch/sweep_detail.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>
#include <tbb/parallel_for.h>
#include <Eigen/Eigenvalues>
#include <memory>
#include <mutex>
#include <numeric>
#include <random>
#include <sstream>

#include "engine/batch/batch.hpp"
#include "engine/batch/sobol.hpp"
#include "engine/error.hpp"
#include "engine/model.hpp"
#include "engine/output/svg_plot.hpp"
#include "engine/output/write_results.hpp"
#include "engine/mesh_gen/generate.hpp"
#include "engine/state.hpp"
#include "engine/step/constraint_stages.hpp"
#include "engine/constraints/point_map.hpp"
#include "engine/tasks/point_compliance.hpp"

namespace tendril::sweep_detail {

// Scatter plots of the first effector's positions in three projections.
void scatter_outputs(const SceneDef& scene, const fs::path& dir, const ResultTable& table, const std::string& prefix,
                     const std::string& color_column, const std::string& color_label, const std::string& what) {
  if (scene.effectors.empty()) return;
  const std::string name = scene.effectors[0].name;
  const int e0 = table.column(name + ".x"), cc = table.column(color_column), cv = table.column("converged");
  std::vector<double> px, py, pz, color;
  std::vector<char> failed;
  for (const ResultTable::Record& r : table.records) {
    if (!table.complete(r) || e0 < 0) continue;
    px.push_back(r.v[e0]);
    py.push_back(r.v[e0 + 1]);
    pz.push_back(r.v[e0 + 2]);
    color.push_back(cc >= 0 ? r.v[cc] : NAN);
    failed.push_back(cv >= 0 && !table.flag(r, cv));
  }
  int n_ok = 0;
  for (char f : failed) n_ok += !f;
  const char* axes[3][2] = {{"x", "y"}, {"x", "z"}, {"y", "z"}};
  const std::vector<double>* data[3][2] = {{&px, &py}, {&px, &pz}, {&py, &pz}};
  for (int k = 0; k < 3; ++k) {
    ScatterPlot p;
    p.title = what + " of " + name + " (" + std::to_string(n_ok) + " equilibria), " + axes[k][0] + "-" + axes[k][1];
    p.x_label = name + "." + axes[k][0];
    p.y_label = name + "." + axes[k][1];
    p.color_label = color_label;
    p.x = *data[k][0];
    p.y = *data[k][1];
    p.color = color;
    p.failed = failed;
    write_scatter_svg((dir / (prefix + "_" + std::string(axes[k][0]) + axes[k][1] + ".svg")).string(), p);
  }
}

}  // namespace tendril::sweep_detail
