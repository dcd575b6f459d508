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

// ---- workspace: forward equilibria over imposed actuator values ----
Plan workspace_plan(const SceneDef& scene) {
  auto model = build_model(scene);
  auto samples = std::make_shared<std::vector<std::vector<double>>>(sweep_samples(scene.sweep));
  Plan p;
  p.n_samples = int(samples->size());
  p.chains = sweep_chains(scene.sweep, *samples);
  p.header = "sample";
  for (const auto& in : scene.sweep.inputs) p.header += "," + in.actuator + ".input";
  p.header += constraint_columns(scene) + ",energy,converged,iterations,residual,qp";
  auto req = std::make_shared<BatchRequest>();
  req->task = scene.task_spec();
  for (const auto& in : scene.sweep.inputs)
    for (int i = 0; i < model->constraints.n_actuators(); ++i)
      if (model->constraints.actuators[i].name == in.actuator) req->actuators.push_back(i);
  req->values = *samples;
  req->chains = p.chains;
  p.run = [model, samples, req](const std::vector<char>& skip, const Sink& sink) {
    run_batch(*model, *req, skip, [&](int c, const std::vector<BatchResult>& rs) {
      std::vector<Row> rows;
      for (const BatchResult& r : rs) {
        std::string s = std::to_string(r.id);
        for (double v : (*samples)[r.id]) (s += ',') += fmt_num(v);
        add_constraint_values(s, r.last);
        add_tail(s, r);
        rows.push_back(std::move(s));
      }
      sink(c, rows);
    });
  };
  p.run_cold = [model, req](const std::vector<int>& ids) { return cold_runs(*model, *req, ids); };
  return p;
}

}  // namespace tendril::sweep_detail
