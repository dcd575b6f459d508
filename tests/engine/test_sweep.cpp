// Batches and sweeps: a batch equals single runs, results do not depend on the thread count,
// a killed sweep resumes to the same file, bad sweep definitions are clear errors.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <fstream>
#include <sstream>

#include "engine/batch/batch.hpp"
#include "engine/batch/sweep.hpp"
#include "engine/error.hpp"
#include "engine/model.hpp"
#include "engine/output/svg_plot.hpp"
#include "engine/state.hpp"
#include "engine/tasks/constrained_task.hpp"
#include "support/test_support.hpp"

using namespace tendril;
namespace fs = std::filesystem;

namespace {

// The Finger workspace scene with a smaller sweep, written next to the mesh it uses.
std::string small_sweep_scene(const std::string& tag, const std::string& sweep) {
  std::ifstream in(test::source_path("scenes/finger/workspace.yaml"));
  std::string text((std::istreambuf_iterator<char>(in)), {});
  text = text.substr(0, text.find("sweep:")) + sweep;
  const fs::path dir = test::temp_dir(tag);
  fs::copy_file(test::source_path("scenes/finger/finger.vtk"), dir / "finger.vtk");
  return test::write_text(dir / "scene.yaml", text);
}

const char* kSweep =
    "sweep:\n  sampling: grid\n  chainLength: 8\n  inputs:\n    - {actuator: cable, range: [0, 12], count: 40}\n";

std::string read(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

int run_cli(const std::string& args) {
  const int status = std::system((std::string(TENDRIL_CLI) + " " + args + " > /dev/null 2>&1").c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

}  // namespace

// Second method: every sample of a warm-started chain equals a cold single run with the same
// imposed value, to the convergence tolerance (1e-6 mm on the tip; residual 1e-8 relative).
TEST(Batch, EqualsSingleRuns) {
  const SceneDef s = load_scene(small_sweep_scene("batch-single", kSweep));
  auto model = build_model(s);
  BatchRequest req;
  req.actuators = {0};
  for (double v : {0.0, 2.0, 4.5, 7.0, 11.0}) req.values.push_back({v});
  req.chains = {{0, 1, 2, 3, 4}};
  const std::vector<BatchResult> batch = run_batch(*model, req);
  ASSERT_EQ(batch.size(), 5u);
  for (int k = 0; k < 5; ++k) {
    SceneDef single = s;
    single.actuators[0].value = req.values[k][0];
    auto m = build_model(single);
    State st = m->make_state();
    const ConstrainedResult r = solve_constrained(*m, st);
    ASSERT_TRUE(r.converged && batch[k].converged);
    for (int a = 0; a < 3; ++a) EXPECT_NEAR(batch[k].last.effector[0][a], r.samples.back().effector[0][a], 1e-6);
    EXPECT_NEAR(batch[k].last.delta[0], req.values[k][0], 1e-8);
  }
  // the warm start saves iterations against the cold first sample of the chain
  int warm = 0;
  for (int k = 1; k < 5; ++k) warm += batch[k].iterations;
  RecordProperty("mean_warm_iterations", std::to_string(warm / 4.0));
}

// Invariant: chains fix the results; 1 and 2 threads give bitwise identical rows.
TEST(Batch, ThreadCountIndependent) {
  const SceneDef s = load_scene(small_sweep_scene("batch-threads", kSweep));
  auto model = build_model(s);
  BatchRequest req;
  req.actuators = {0};
  req.values = sweep_samples(s.sweep);
  req.chains = sweep_chains(s.sweep, req.values);
  std::vector<BatchResult> one, two;
  {
    tbb::global_control c(tbb::global_control::max_allowed_parallelism, 1);
    one = run_batch(*model, req);
  }
  {
    tbb::global_control c(tbb::global_control::max_allowed_parallelism, 2);
    two = run_batch(*model, req);
  }
  ASSERT_EQ(one.size(), two.size());
  for (std::size_t i = 0; i < one.size(); ++i) {
    EXPECT_EQ(one[i].last.effector, two[i].last.effector) << i;
    EXPECT_EQ(one[i].last.lambda, two[i].last.lambda) << i;
    EXPECT_EQ(one[i].iterations, two[i].iterations) << i;
  }
}

// A sweep killed in the middle (the process dies like kill -9 after 2 chains) and restarted
// with the same command ends with the same results.csv as an uninterrupted run: every sample
// once, sorted, nothing finished recomputed.
TEST(Sweep, ResumesAfterAKill) {
  const std::string scene = small_sweep_scene("sweep-resume", kSweep);
  const fs::path whole = test::temp_dir("sweep-whole"), killed = test::temp_dir("sweep-killed");
  ASSERT_EQ(run_cli("sweep " + scene + " --out " + whole.string() + " -q"), 0);
  setenv("TENDRIL_TEST_KILL_AFTER_CHAINS", "2", 1);
  const int rc = run_cli("sweep " + scene + " --out " + killed.string() + " -q -j 1");
  unsetenv("TENDRIL_TEST_KILL_AFTER_CHAINS");
  EXPECT_EQ(rc, 137);
  const std::string partial = read(killed / "results.csv");
  const int partial_rows = int(std::count(partial.begin(), partial.end(), '\n')) - 1;
  EXPECT_EQ(partial_rows, 16);  // two chains of 8
  ASSERT_EQ(run_cli("sweep " + scene + " --out " + killed.string() + " -q"), 0);
  EXPECT_EQ(read(killed / "results.csv"), read(whole / "results.csv"));
  // the pictures: three projections of the effector's workspace, one marker per sample
  for (const char* proj : {"xy", "xz", "yz"}) {
    const std::string svg = read(whole / ("workspace_" + std::string(proj) + ".svg"));
    std::size_t circles = 0;
    for (std::size_t p = svg.find("<circle"); p != std::string::npos; p = svg.find("<circle", p + 1)) ++circles;
    EXPECT_EQ(circles, 40u) << proj;
    EXPECT_NE(svg.find("tip." + std::string(1, proj[0])), std::string::npos);  // axis label
  }
  const std::string meta = read(killed / "sweep.json");
  EXPECT_NE(meta.find("\"computed_last_run\": 24"), std::string::npos) << meta;
}

TEST(Sweep, BadDefinitionsAreClearErrors) {
  auto expect_error = [](const std::string& sweep, const std::string& message) {
    try {
      load_scene(small_sweep_scene("sweep-bad", sweep));
      ADD_FAILURE() << "accepted: " << sweep;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(message), std::string::npos) << e.what();
    }
  };
  expect_error("sweep:\n  inputs:\n    - {actuator: cable, range: [0, 12], count: 0}\n", "the sample count must be at least 1");
  expect_error("sweep:\n  inputs:\n    - {actuator: cable, range: [5, 5], count: 3}\n", "the range is empty");
  expect_error("sweep:\n  sampling: random\n  samples: 0\n  inputs:\n    - {actuator: cable, range: [0, 1]}\n",
               "the sample count must be at least 1");
  expect_error("sweep:\n  inputs:\n    - {actuator: cable, range: [0, 20], count: 3}\n", "leaves the actuator's limits");
  expect_error("sweep:\n  inputs:\n    - {actuator: motor, range: [0, 1], count: 3}\n", "no actuator is named 'motor'");
  // an output folder holding another sweep, or foreign results, is never overwritten
  const std::string a = small_sweep_scene("sweep-a", kSweep);
  const std::string b = small_sweep_scene("sweep-b", "sweep:\n  chainLength: 8\n  inputs:\n    - {actuator: cable, range: [0, 6], count: 10}\n");
  const fs::path out = test::temp_dir("sweep-out");
  ASSERT_EQ(run_cli("sweep " + a + " --out " + out.string() + " -q"), 0);
  const std::string before = read(out / "results.csv");
  EXPECT_EQ(run_cli("sweep " + b + " --out " + out.string() + " -q"), 1);
  EXPECT_EQ(read(out / "results.csv"), before);
  const fs::path foreign = test::temp_dir("sweep-foreign");
  test::write_text(foreign / "results.csv", "precious\n");
  EXPECT_EQ(run_cli("sweep " + a + " --out " + foreign.string() + " -q"), 1);
  EXPECT_EQ(read(foreign / "results.csv"), "precious\n");
}

// Reference: hand-picked tick sets (steps of 1, 2 or 5 x 10^k covering the range).
TEST(SvgPlot, NiceTicks) {
  EXPECT_EQ(nice_ticks(0, 10, 5), (std::vector<double>{0, 2, 4, 6, 8, 10}));
  EXPECT_EQ(nice_ticks(-103.2, -89.5, 6), (std::vector<double>{-100, -95, -90}));  // raw step 2.28 -> 5
  const auto t = nice_ticks(0.013, 0.0187, 4);
  ASSERT_FALSE(t.empty());
  EXPECT_NEAR(t[1] - t[0], 0.002, 1e-15);
}

// `mpirun -n 2 tendril sweep` shards the chains over two ranks and rank 0 writes the same
// results.csv as a one-process run (byte for byte: chains fix the results). Skipped only when
// the tool was built without MPI or mpirun is missing.
TEST(Sweep, TwoMpiRanksWriteTheOneProcessFile) {
  if (std::system("command -v mpirun > /dev/null 2>&1") != 0) GTEST_SKIP() << "mpirun not installed";
  const std::string scene = small_sweep_scene("sweep-mpi", kSweep);
  const fs::path one = test::temp_dir("sweep-mpi-1"), two = test::temp_dir("sweep-mpi-2");
  ASSERT_EQ(run_cli("sweep " + scene + " --out " + one.string() + " -q"), 0);
  const std::string cmd = "OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 timeout 120 mpirun -n 2 --oversubscribe " +
                          std::string(TENDRIL_CLI) + " sweep " + scene + " --out " + two.string() + " -q -j 1 > " +
                          (two / "log.txt").string() + " 2>&1";
  const int status = std::system(cmd.c_str());
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << read(two / "log.txt");
  if (read(two / "log.txt").find("2 rank(s)") == std::string::npos) GTEST_SKIP() << "tendril built without MPI";
  EXPECT_EQ(read(two / "results.csv"), read(one / "results.csv"));
  for (const auto& e : fs::directory_iterator(two)) EXPECT_NE(e.path().extension(), ".part") << e.path();
}
