// Batches and sweeps: a batch equals single runs, results do not depend on the thread count,
// a killed sweep resumes to the same file, bad sweep definitions are clear errors.
#include <gtest/gtest.h>

#include <chrono>
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/file.h>
#include <sys/wait.h>
#include <unistd.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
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
  int cold = 0;
  for (int k = 0; k < 5; ++k) {
    SceneDef single = s;
    single.actuators[0].value = req.values[k][0];
    auto m = build_model(single);
    State st = m->make_state();
    const ConstrainedResult r = solve_constrained(*m, st, single.task_spec());
    ASSERT_TRUE(r.converged && batch[k].converged);
    for (int a = 0; a < 3; ++a) EXPECT_NEAR(batch[k].last.effector[0][a], r.samples.back().effector[0][a], 1e-6);
    EXPECT_NEAR(batch[k].last.delta[0], req.values[k][0], 1e-8);
    if (k > 0) cold += r.iterations;
  }
  // strokes 2-4.5 mm apart: the warm start saves nothing here (measured 10 iterations a sample
  // both ways: the lambda and effector tests, not the start, set the count)
  int warm = 0;
  for (int k = 1; k < 5; ++k) warm += batch[k].iterations;
  RecordProperty("mean_warm_iterations", std::to_string(warm / 4.0));
  RecordProperty("mean_cold_iterations", std::to_string(cold / 4.0));
  EXPECT_LE(warm, cold);
}

// The warm start saves iterations at a sweep's own spacing (the shipped grid: 0.3 mm): chained
// samples after the first three (the quadratic predictor's history) take at most half the
// iterations of the same samples solved from rest, with the same answers (1e-6 mm).
TEST(Batch, WarmStartSavesIterationsAtSweepSpacing) {
  const SceneDef s = load_scene(small_sweep_scene("batch-warm", kSweep));
  auto model = build_model(s);
  BatchRequest chained, cold;
  chained.actuators = cold.actuators = {0};
  for (int k = 0; k < 8; ++k) chained.values.push_back({5.0 + 0.3 * k});
  cold.values = chained.values;
  chained.chains = {{0, 1, 2, 3, 4, 5, 6, 7}};
  for (int k = 0; k < 8; ++k) cold.chains.push_back({k});
  const std::vector<BatchResult> w = run_batch(*model, chained), c = run_batch(*model, cold);
  int warm_it = 0, cold_it = 0;
  for (int k = 3; k < 8; ++k) {
    ASSERT_TRUE(w[k].converged && c[k].converged);
    warm_it += w[k].iterations;
    cold_it += c[k].iterations;
    for (int a = 0; a < 3; ++a) EXPECT_NEAR(w[k].last.effector[0][a], c[k].last.effector[0][a], 1e-6);
  }
  RecordProperty("warm_iterations", std::to_string(warm_it));
  RecordProperty("cold_iterations", std::to_string(cold_it));
  EXPECT_LE(2 * warm_it, cold_it) << warm_it << " vs " << cold_it;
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

namespace {

// The CLI with its stderr kept in `log`.
int run_cli_logged(const std::string& args, const fs::path& log) {
  const int status =
      std::system((std::string(TENDRIL_CLI) + " " + args + " > /dev/null 2> " + log.string()).c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// `tendril sweep SCENE --out DIR -q -j 1` started in the background (stdout and stderr to `log`).
pid_t spawn_sweep(const std::string& scene, const fs::path& dir, const fs::path& log) {
  const std::string cli = TENDRIL_CLI, out = dir.string();
  const char* argv[] = {cli.c_str(), "sweep", scene.c_str(), "--out", out.c_str(), "-q", "-j", "1", nullptr};
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 1, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&fa, 2, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, cli.c_str(), &fa, nullptr, const_cast<char* const*>(argv), environ);
  posix_spawn_file_actions_destroy(&fa);
  return rc == 0 ? pid : -1;
}

int wait_exit(pid_t pid) {
  int status = 0;
  if (waitpid(pid, &status, 0) != pid) return -2;
  return WIFEXITED(status) ? WEXITSTATUS(status) : WIFSIGNALED(status) ? 128 + WTERMSIG(status) : -1;
}

const char* kLongerSweep =
    "sweep:\n  sampling: grid\n  chainLength: 8\n  inputs:\n    - {actuator: cable, range: [0, 12], count: 4000}\n";

}  // namespace

// A sweep killed with SIGKILL at 24 random moments (seeded; while loading, computing, appending rows
// or writing the final files) and restarted each time loses nothing and duplicates nothing: the
// finished results.csv equals, byte for byte, that of an uninterrupted run (the reference), every
// sample id once. The kill moments are drawn from 5 ms to a sixteenth of the uninterrupted run's
// time, so on a fast machine as on a slow one the 24 resumed runs together do less than the whole
// work and almost every one is killed (a fixed range let a fast machine finish half of them first).
TEST(Sweep, SurvivesRepeatedKillNine) {
  const std::string scene = small_sweep_scene("sweep-kill9", kLongerSweep);
  const fs::path whole = test::temp_dir("sweep-kill9-whole"), killed = test::temp_dir("sweep-kill9-killed");
  const auto t0 = std::chrono::steady_clock::now();
  ASSERT_EQ(run_cli("sweep " + scene + " --out " + whole.string() + " -q"), 0);
  const int whole_ms = int(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
  std::printf("uninterrupted sweep: %d ms\n", whole_ms);
  std::mt19937 rng(2026);
  std::uniform_int_distribution<int> delay_ms(5, std::max(20, whole_ms / 16));
  int kills = 0, finished_early = 0;
  for (int k = 0; k < 24; ++k) {
    const pid_t pid = spawn_sweep(scene, killed, killed.parent_path() / "kill9.log");
    ASSERT_GT(pid, 0);
    usleep(useconds_t(1000 * delay_ms(rng)));
    ::kill(pid, SIGKILL);
    const int rc = wait_exit(pid);
    if (rc == 128 + SIGKILL) ++kills;
    else {
      ASSERT_EQ(rc, 0) << read(killed.parent_path() / "kill9.log");
      ++finished_early;
    }
  }
  EXPECT_GE(kills, 20) << finished_early << " runs finished before their kill";
  ASSERT_EQ(run_cli("sweep " + scene + " --out " + killed.string() + " -q"), 0);
  const std::string text = read(killed / "results.csv");
  EXPECT_EQ(text, read(whole / "results.csv"));
  // every id once (the equality above implies it; this names the failure if it does not hold)
  std::map<int, int> seen;
  std::istringstream in(text);
  std::string line;
  std::getline(in, line);  // header
  while (std::getline(in, line)) ++seen[std::stoi(line.substr(0, line.find(',')))];
  EXPECT_EQ(seen.size(), 4000u);
  for (const auto& [id, n] : seen) EXPECT_EQ(n, 1) << "sample " << id;
  EXPECT_FALSE(fs::exists(killed / "sweep.lock"));
}

// Two sweeps started together into one folder: exactly one runs, the other is refused at once
// with exit 1 and a message naming the folder and the running owner (its pid); the results are
// those of one uninterrupted run. A lock file left by a killed sweep is stale (nobody holds its
// lock) and is taken over with a warning; a lock held by a live process refuses the sweep.
TEST(Sweep, OneWriterPerFolder) {
  const std::string scene = small_sweep_scene("sweep-two", kLongerSweep);
  const fs::path whole = test::temp_dir("sweep-two-whole"), out = test::temp_dir("sweep-two-out");
  ASSERT_EQ(run_cli("sweep " + scene + " --out " + whole.string() + " -q"), 0);
  const fs::path log_a = out.parent_path() / "two-a.log", log_b = out.parent_path() / "two-b.log";
  const pid_t a = spawn_sweep(scene, out, log_a), b = spawn_sweep(scene, out, log_b);
  ASSERT_GT(a, 0);
  ASSERT_GT(b, 0);
  const int rc_a = wait_exit(a), rc_b = wait_exit(b);
  EXPECT_EQ(std::min(rc_a, rc_b), 0) << read(log_a) << read(log_b);
  EXPECT_EQ(std::max(rc_a, rc_b), 1) << read(log_a) << read(log_b);
  const std::string refused = read(rc_a == 1 ? log_a : log_b);
  const pid_t owner = rc_a == 1 ? b : a;
  EXPECT_NE(refused.find("another sweep is writing into this folder (pid " + std::to_string(owner)), std::string::npos)
      << refused;
  EXPECT_EQ(read(out / "results.csv"), read(whole / "results.csv"));
  EXPECT_FALSE(fs::exists(out / "sweep.lock"));

  // a live holder (this process) refuses the sweep; released, the stale file is taken over
  const fs::path held = test::temp_dir("sweep-held");
  const int fd = ::open((held / "sweep.lock").c_str(), O_RDWR | O_CREAT, 0644);
  ASSERT_GE(fd, 0);
  ASSERT_EQ(::flock(fd, LOCK_EX | LOCK_NB), 0);
  const std::string me = "pid " + std::to_string(::getpid()) + " on test\n";
  ASSERT_EQ(::write(fd, me.data(), me.size()), ssize_t(me.size()));
  const fs::path log = held.parent_path() / "held.log";
  EXPECT_EQ(run_cli_logged("sweep " + scene + " --out " + held.string() + " -q", log), 1);
  EXPECT_NE(read(log).find("(pid " + std::to_string(::getpid()) + " on test)"), std::string::npos) << read(log);
  EXPECT_FALSE(fs::exists(held / "results.csv"));
  ::close(fd);  // the lock is released; the file stays, as after a kill -9
  EXPECT_EQ(run_cli_logged("sweep " + scene + " --out " + held.string() + " -q", log), 0) << read(log);
  EXPECT_NE(read(log).find("took over a stale lock"), std::string::npos) << read(log);
  EXPECT_EQ(read(held / "results.csv"), read(whole / "results.csv"));
  EXPECT_FALSE(fs::exists(held / "sweep.lock"));
}

// The resume fingerprint covers the content of the files the scene reads: the mesh edited between
// a killed sweep and its restart is refused (exit 1, naming the mesh), and with the mesh restored
// the sweep resumes to the uninterrupted run's results.
TEST(Sweep, ResumeRefusesAnEditedMesh) {
  const std::string scene = small_sweep_scene("sweep-mesh", kSweep);
  const fs::path mesh = fs::path(scene).parent_path() / "finger.vtk";
  const fs::path whole = test::temp_dir("sweep-mesh-whole"), killed = test::temp_dir("sweep-mesh-killed");
  ASSERT_EQ(run_cli("sweep " + scene + " --out " + whole.string() + " -q"), 0);
  setenv("TENDRIL_TEST_KILL_AFTER_CHAINS", "2", 1);
  EXPECT_EQ(run_cli("sweep " + scene + " --out " + killed.string() + " -q -j 1"), 137);
  unsetenv("TENDRIL_TEST_KILL_AFTER_CHAINS");
  const std::string original = read(mesh);
  // one byte of the node coordinates changed (binary VTK): the same length, a different body
  std::string edited = original;
  const std::size_t at = edited.find("POINTS");
  ASSERT_NE(at, std::string::npos);
  const std::size_t digit = edited.find_first_of("123456789", edited.find('\n', at) + 1);
  ASSERT_NE(digit, std::string::npos);
  edited[digit] = edited[digit] == '9' ? '8' : char(edited[digit] + 1);
  test::write_text(mesh, edited);
  const fs::path log = killed.parent_path() / "mesh.log";
  EXPECT_EQ(run_cli_logged("sweep " + scene + " --out " + killed.string() + " -q", log), 1);
  EXPECT_NE(read(log).find("the mesh " + fs::absolute(mesh).string() + " changed since"), std::string::npos) << read(log);
  test::write_text(mesh, original);
  ASSERT_EQ(run_cli("sweep " + scene + " --out " + killed.string() + " -q"), 0);
  EXPECT_EQ(read(killed / "results.csv"), read(whole / "results.csv"));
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

namespace {

// The Finger reachability scene with a smaller grid, next to its mesh.
std::string reach_scene(const std::string& tag, const std::string& sweep) {
  std::ifstream in(test::source_path("scenes/finger/reachability.yaml"));
  std::string text((std::istreambuf_iterator<char>(in)), {});
  text = text.substr(0, text.find("sweep:")) + sweep;
  const fs::path dir = test::temp_dir(tag);
  fs::copy_file(test::source_path("scenes/finger/finger.vtk"), dir / "finger.vtk");
  return test::write_text(dir / "scene.yaml", text);
}

std::vector<std::vector<std::string>> csv_rows(const fs::path& p) {
  std::vector<std::vector<std::string>> out;
  std::ifstream in(p);
  for (std::string line; std::getline(in, line);) {
    std::vector<std::string> cols;
    std::stringstream ls(line);
    for (std::string c; std::getline(ls, c, ',');) cols.push_back(c);
    out.push_back(cols);
  }
  return out;
}

int col(const std::vector<std::string>& header, const std::string& name) {
  const auto it = std::find(header.begin(), header.end(), name);
  return it == header.end() ? -1 : int(it - header.begin());
}

const char* kReach = "sweep:\n  kind: reachability\n  chainLength: 4\n  inputs:\n    - {target: tip.y, range: [-10, 60], count: 8}\n";

}  // namespace

// Reachability through the inverse model. References: a reachable target is met to the goal
// tolerance of the inverse task (1e-6 of the body size, about 1e-4 mm; asserted below 1e-5 mm
// relative to the finger's ~110 mm), an unreachable one comes back flagged with the limit that
// stops it, and every row equals a cold single inverse run with that goal (1e-6 mm, 1e-6 relative
// on the tension).
TEST(Reachability, TargetsThroughTheInverseModel) {
  const std::string scene = reach_scene("reach", kReach);
  const fs::path out = test::temp_dir("reach-out");
  ASSERT_EQ(run_cli("sweep " + scene + " --out " + out.string() + " -q"), 0);
  const auto rows = csv_rows(out / "results.csv");
  ASSERT_EQ(rows.size(), 9u);
  const auto& h = rows[0];
  const int target = col(h, "tip.y.target"), y = col(h, "tip.y"), err = col(h, "tip.error"), act = col(h, "cable.active"),
            reached = col(h, "reached"), lambda = col(h, "cable.lambda"), delta = col(h, "cable.delta");
  ASSERT_TRUE(target > 0 && y > 0 && err > 0 && act > 0 && reached > 0 && lambda > 0 && delta > 0);
  const SceneDef s = load_scene(scene);
  int n_reached = 0, n_slack = 0, n_stroke = 0;
  for (std::size_t i = 1; i < rows.size(); ++i) {
    const auto& r = rows[i];
    const double t = std::stod(r[target]), e = std::stod(r[err]);
    EXPECT_NEAR(e, std::abs(std::stod(r[y]) - t), 1e-9);
    if (r[reached] == "1") {
      ++n_reached;
      EXPECT_LT(e, 1e-5);
      EXPECT_EQ(r[act], "0");
    } else {
      EXPECT_GT(e, 1e-3);
      EXPECT_NE(r[act], "0");  // an active limit explains it
      if (r[act] == "-1") {
        ++n_slack;
        EXPECT_EQ(std::stod(r[lambda]), 0.0);
      }
      if (r[act] == "2") {
        ++n_stroke;
        EXPECT_NEAR(std::stod(r[delta]), 15.0, 1e-5);
      }
    }
    // second method: a single cold inverse run with this goal
    SceneDef single = s;
    single.sweep = {};
    single.effectors[0].goal[1] = t;
    auto m = build_model(single);
    State st = m->make_state();
    const ConstrainedResult cr = solve_constrained(*m, st, single.task_spec());
    EXPECT_NEAR(cr.samples.back().effector[0][1], std::stod(r[y]), 1e-6) << "target " << t;
    EXPECT_NEAR(cr.samples.back().lambda[0], std::stod(r[lambda]), 1e-6 * std::max(1.0, std::abs(cr.samples.back().lambda[0])));
  }
  EXPECT_GE(n_reached, 2);
  EXPECT_GE(n_slack, 1);   // targets below the sagging rest tip: the cable would have to push
  EXPECT_GE(n_stroke, 1);  // targets above what 15 mm of stroke gives
  const std::string meta = read(out / "sweep.json");
  EXPECT_NE(meta.find("\"kind\": \"reachability\""), std::string::npos);
  EXPECT_NE(meta.find("\"cold_check\""), std::string::npos);
  EXPECT_TRUE(fs::exists(out / "reachability_xy.svg"));
}

TEST(Reachability, BadDefinitionsAreClearErrors) {
  auto expect_error = [](const std::string& sweep, const std::string& message) {
    try {
      load_scene(reach_scene("reach-bad", sweep));
      ADD_FAILURE() << "accepted: " << sweep;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(message), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("scene.yaml:"), std::string::npos) << e.what();
    }
  };
  expect_error("sweep:\n  kind: reachability\n  inputs:\n    - {target: tip.x, range: [0, 1], count: 3}\n", "does not control x");
  expect_error("sweep:\n  kind: reachability\n  inputs:\n    - {target: hand.y, range: [0, 1], count: 3}\n", "no effector is named 'hand'");
  expect_error("sweep:\n  kind: reachability\n  inputs:\n    - {target: tip.y, range: [1, 1], count: 3}\n", "the range is empty");
  expect_error("sweep:\n  kind: reachability\n  sampling: sobol\n  inputs:\n    - {target: tip.y, range: [0, 1]}\n", "need `samples`");
  expect_error("sweep:\n  kind: workspace\n  inputs:\n    - {actuator: cable, range: [0, 1], count: 3}\n", "runs the forward task");
}

namespace {

const char* kDesign =
    "sweep:\n  kind: design\n  coldCheck: 0\n  inputs:\n    - {parameter: material.youngModulus, values: [12000, 18000, 24000]}\n"
    "  load: {actuator: cable, values: [0, 3, 6, 9]}\n";

}  // namespace

// Material-only designs share the base Model's symbolic factorization: with_material keeps the
// pointer, and a 3-design sweep runs exactly one symbolic analysis (counted, not assumed).
TEST(DesignSweep, MaterialOnlyReusesTheSymbolicFactorization) {
  const SceneDef s = load_scene(small_sweep_scene("design-share", kDesign));
  auto base = build_model(s);
  MaterialDef mat = s.material;
  mat.young = 30000;
  const long before = symbolic_analysis_count();
  auto soft = with_material(*base, s, mat);
  EXPECT_EQ(symbolic_analysis_count(), before);
  EXPECT_EQ(soft->symbolic.get(), base->symbolic.get());
  EXPECT_EQ(soft->lambda[0] / base->lambda[0], 30000.0 / 18000.0);
  const fs::path out = test::temp_dir("design-share-out");
  const long start = symbolic_analysis_count();
  run_sweep(s.path, out.string(), false);
  EXPECT_EQ(symbolic_analysis_count() - start, 1);
}

// Second method: each design's rows equal single forward runs with that modulus and imposed
// stroke (1e-6 mm on the tip); designs.csv has one row per design, the curves one path each.
TEST(DesignSweep, RowsEqualSingleRunsAndCurvesAreDrawn) {
  const std::string scene = small_sweep_scene("design-single", kDesign);
  const fs::path out = test::temp_dir("design-single-out");
  ASSERT_EQ(run_cli("sweep " + scene + " --out " + out.string() + " -q"), 0);
  const auto rows = csv_rows(out / "results.csv");
  ASSERT_EQ(rows.size(), 13u);
  const auto& h = rows[0];
  const int e = col(h, "material.youngModulus"), load = col(h, "cable.input"), ty = col(h, "tip.y"), dy = col(h, "tip.dy");
  ASSERT_TRUE(e > 0 && load > 0 && ty > 0 && dy > 0);
  EXPECT_EQ(h[1], "design");
  const SceneDef s = load_scene(scene);
  for (int i : {4, 7, 12}) {
    SceneDef single = s;
    single.sweep = {};
    single.material.young = std::stod(rows[i][e]);
    single.actuators[0].value = std::stod(rows[i][load]);
    auto m = build_model(single);
    State st = m->make_state();
    const ConstrainedResult r = solve_constrained(*m, st, single.task_spec());
    ASSERT_TRUE(r.converged) << r.status << " " << r.divergence;
    EXPECT_NEAR(r.samples.back().effector[0][1], std::stod(rows[i][ty]), 1e-6) << i;
    EXPECT_NEAR(std::stod(rows[i][dy]), std::stod(rows[i][ty]) - 7.5, 1e-9);
  }
  const auto designs = csv_rows(out / "designs.csv");
  ASSERT_EQ(designs.size(), 4u);
  const std::string svg = read(out / "design_tip_displacement.svg");
  std::size_t paths = 0;
  for (std::size_t p = svg.find("class=\"series\""); p != std::string::npos; p = svg.find("class=\"series\"", p + 1)) ++paths;
  EXPECT_EQ(paths, 3u);
  EXPECT_NE(svg.find("youngModulus=12000"), std::string::npos);  // legend
}

// A coarse bellows: geometry changes rebuild the Model (one analysis per geometry), pressure
// lengthens every design, the design goal is named, and a killed design sweep resumes to the
// same file.
// With the consistent tangent every design converges too, and the stiffness columns (the point
// compliance, now factored the way the solves factor the tangent) are finite. Before, the
// compliance factorized the exact tangent directly: where it was indefinite the sample ended as a
// NaN row (3 of these 12).
TEST(DesignSweep, ConsistentTangentConvergesEveryDesign) {
  std::string scene = small_sweep_scene("design-consistent", kDesign);
  {
    std::ifstream in(scene);
    std::string text((std::istreambuf_iterator<char>(in)), {});
    const std::size_t at = text.find("solver: {");
    ASSERT_NE(at, std::string::npos);
    text.insert(at + 9, "tangent: consistent, ");
    test::write_text(fs::path(scene), text);
  }
  const fs::path out = test::temp_dir("design-consistent-out");
  ASSERT_EQ(run_cli("sweep " + scene + " --out " + out.string() + " -q"), 0);
  const auto rows = csv_rows(out / "results.csv");
  ASSERT_EQ(rows.size(), 13u);
  const int conv = col(rows[0], "converged"), ky = col(rows[0], "tip.ky");
  ASSERT_TRUE(conv > 0 && ky > 0);
  for (std::size_t i = 1; i < rows.size(); ++i) {
    EXPECT_EQ(rows[i][conv], "1") << "row " << i;
    EXPECT_TRUE(std::isfinite(std::stod(rows[i][ky]))) << "row " << i;
  }
}

TEST(DesignSweep, BellowsGeometryAndResume) {
  const fs::path dir = test::temp_dir("design-bellows");
  const std::string scene = test::write_text(dir / "design.yaml",
      "units: mm-kg-s\n"
      "mesh: {generator: bellows, outerRadius: 10, wallThickness: 1.5, folds: 2, foldDepth: 3, foldPitch: 6, capThickness: 2, meshSize: 2.5}\n"
      "material: {youngModulus: 1000, poissonRatio: 0.45}\n"
      "fixed:\n  - box: [-100, -100, -1.0e-6, 100, 100, 1.0e-6]\n"
      "actuators:\n  - {name: chamber, type: cavity, surfaceRegion: cavity, valueType: pressure, value: 0}\n"
      "task: forward\nsolver: {linear: cholmod, tolerance: 1.0e-7, maxIterations: 100}\n"
      "lambdaTolerance: 1.0e-7\neffectorTolerance: 1.0e-7\n"
      "sweep:\n  kind: design\n  coldCheck: 1\n  inputs:\n    - {parameter: mesh.wallThickness, values: [1.25, 1.5]}\n"
      "    - {parameter: material.youngModulus, values: [1000, 2000]}\n"
      "  load: {actuator: chamber, values: [0, 10, 20]}\n  target: {metric: elongation, value: 0.02, load: 15}\n");
  const fs::path whole = test::temp_dir("design-bellows-whole"), killed = test::temp_dir("design-bellows-killed");
  const long start = symbolic_analysis_count();
  run_sweep(scene, whole.string(), false);
  EXPECT_EQ(symbolic_analysis_count() - start, 2);  // two geometries, the moduli share each one's analysis
  const auto rows = csv_rows(whole / "results.csv");
  ASSERT_EQ(rows.size(), 13u);
  const int el = col(rows[0], "elongation"), conv = col(rows[0], "converged");
  for (std::size_t i = 1; i < rows.size(); ++i) {
    EXPECT_EQ(rows[i][conv], "1") << i;
    if ((i - 1) % 3 > 0) {
      EXPECT_GT(std::stod(rows[i][el]), 0) << i;
    }
  }
  const auto designs = csv_rows(whole / "designs.csv");
  ASSERT_EQ(designs.size(), 5u);
  EXPECT_EQ(std::count_if(designs.begin() + 1, designs.end(), [&](const auto& r) { return r.back() == "1"; }), 1);
  const std::string meta = read(whole / "sweep.json");
  EXPECT_NE(meta.find("\"best_design\""), std::string::npos);
  // stiffer walls and material lengthen less: the softest design extends the most
  EXPECT_GT(std::stod(designs[1][col(designs[0], "elongation_at_max_load")]),
            std::stod(designs[4][col(designs[0], "elongation_at_max_load")]));
  // tip stiffness at the first load (rest, no weight: the tangent is the linear stiffness)
  // scales with Young's modulus: designs 0 and 2 share the geometry, E 1000 and 2000
  for (const char* k : {"tip_kx_first_load", "tip_kz_first_load"}) {
    const double soft = std::stod(designs[1][col(designs[0], k)]), stiff = std::stod(designs[3][col(designs[0], k)]);
    EXPECT_GT(soft, 0) << k;
    EXPECT_NEAR(stiff / soft, 2.0, 1e-6) << k;
  }
  // and is reported at the largest load too
  EXPECT_TRUE(std::isfinite(std::stod(designs[1][col(designs[0], "tip_kz_max_load")])));
  setenv("TENDRIL_TEST_KILL_AFTER_CHAINS", "1", 1);
  EXPECT_EQ(run_cli("sweep " + scene + " --out " + killed.string() + " -q -j 1"), 137);
  unsetenv("TENDRIL_TEST_KILL_AFTER_CHAINS");
  ASSERT_EQ(run_cli("sweep " + scene + " --out " + killed.string() + " -q"), 0);
  const auto a = csv_rows(killed / "results.csv"), b = csv_rows(whole / "results.csv");
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(a[i].size(), b[i].size());
    for (std::size_t k = 0; k < a[i].size(); ++k) {
      if (i == 0 || k < 2 || a[0][k] == "qp") {
        EXPECT_EQ(a[i][k], b[i][k]);
        continue;
      }
      const double x = std::stod(a[i][k]), y = std::stod(b[i][k]);
      if (a[0][k] == "residual" || a[0][k] == "iterations") continue;
      EXPECT_NEAR(x, y, 1e-6 * std::max(1.0, std::abs(y))) << a[0][k] << " row " << i;
    }
  }
  EXPECT_NE(read(killed / "sweep.json").find("\"computed_last_run\": 9"), std::string::npos);
}

TEST(DesignSweep, BadDefinitionsAreClearErrors) {
  auto expect_error = [](const std::string& sweep, const std::string& message) {
    try {
      load_scene(small_sweep_scene("design-bad", sweep));
      ADD_FAILURE() << "accepted: " << sweep;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(message), std::string::npos) << e.what();
    }
  };
  const std::string load = "  load: {actuator: cable, values: [0, 3]}\n";
  expect_error("sweep:\n  kind: design\n  inputs:\n    - {parameter: material.youngModulus, values: []}\n" + load, "the list of values is empty");
  expect_error("sweep:\n  kind: design\n  inputs:\n    - {parameter: material.youngModulus, range: [5, 5], count: 2}\n" + load, "the range is empty");
  expect_error("sweep:\n  kind: design\n  inputs:\n    - {parameter: material.poissonRatio, values: [0.3, 0.5]}\n" + load, "must lie in (-1, 0.5)");
  expect_error("sweep:\n  kind: design\n  inputs:\n    - {parameter: mesh.folds, values: [2]}\n" + load, "need a generated mesh");
  expect_error("sweep:\n  kind: design\n  inputs:\n    - {parameter: material.youngModulus, values: [1000]}\n", "needs load");
  expect_error("sweep:\n  kind: design\n  inputs:\n    - {parameter: material.youngModulus, values: [1000]}\n"
               "  load: {actuator: cable, values: [0, 30]}\n", "leaves the actuator's limits");
  // a geometry value outside the generator's range names the sweep input
  const fs::path dir = test::temp_dir("design-bad-geo");
  const std::string scene = test::write_text(dir / "d.yaml",
      "mesh: {generator: bellows, folds: 2}\nmaterial: {youngModulus: 1000, poissonRatio: 0.45}\n"
      "fixed:\n  - box: [-100, -100, -1.0e-6, 100, 100, 1.0e-6]\n"
      "actuators:\n  - {name: chamber, type: cavity, surfaceRegion: cavity, valueType: pressure, value: 0}\n"
      "task: forward\n"
      "sweep:\n  kind: design\n  inputs:\n    - {parameter: mesh.wallThickness, values: [1, 7]}\n"
      "  load: {actuator: chamber, values: [0, 5]}\n");
  try {
    load_scene(scene);
    ADD_FAILURE() << "accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("d.yaml:11: sweep.inputs[0]: mesh.wallThickness: 7 is outside its valid range"), std::string::npos) << e.what();
  }
}

// A 2-rank sweep killed (each rank dies after its first chain) and restarted with 2 ranks ends
// with the one-process file: part files are read back, nothing lost or duplicated.
TEST(Sweep, TwoMpiRanksResumeAfterAKill) {
  if (std::system("command -v mpirun > /dev/null 2>&1") != 0) GTEST_SKIP() << "mpirun not installed";
  const std::string scene = small_sweep_scene("sweep-mpi-resume", kSweep);
  const fs::path one = test::temp_dir("sweep-mpi-resume-1"), two = test::temp_dir("sweep-mpi-resume-2");
  ASSERT_EQ(run_cli("sweep " + scene + " --out " + one.string() + " -q"), 0);
  const std::string mpi = "OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 timeout 120 mpirun -n 2 --oversubscribe ";
  const std::string cmd = mpi + std::string(TENDRIL_CLI) + " sweep " + scene + " --out " + two.string() + " -q -j 1 > " +
                          (two / "log.txt").string() + " 2>&1";
  setenv("TENDRIL_TEST_KILL_AFTER_CHAINS", "1", 1);
  const int killed = std::system(cmd.c_str());
  unsetenv("TENDRIL_TEST_KILL_AFTER_CHAINS");
  EXPECT_FALSE(WIFEXITED(killed) && WEXITSTATUS(killed) == 0);
  bool parts = false;
  for (const auto& e : fs::directory_iterator(two)) parts |= e.path().extension() == ".part";
  if (!parts) GTEST_SKIP() << "tendril built without MPI (no part files)";
  const int status = std::system(cmd.c_str());
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << read(two / "log.txt");
  EXPECT_EQ(read(two / "results.csv"), read(one / "results.csv"));
  for (const auto& e : fs::directory_iterator(two)) EXPECT_NE(e.path().extension(), ".part") << e.path();
}

// Failed samples are accounted apart: a sweep whose far samples cannot converge in 5
// iterations puts only the converged ones in the iteration histogram (their counts sum to the
// converged rows), counts the others in failed_samples (the rows with converged 0), and draws
// them as crosses in the workspace pictures, not as equilibria.
TEST(Sweep, FailedSamplesHaveTheirOwnBucketAndMarker) {
  std::string scene = small_sweep_scene("sweep-failed", kSweep);
  {
    std::ifstream in(scene);
    std::string text((std::istreambuf_iterator<char>(in)), {});
    const std::size_t at = text.find("maxIterations: 100");
    ASSERT_NE(at, std::string::npos);
    text.replace(at, 18, "maxIterations: 5");
    test::write_text(scene, text);
  }
  const fs::path out = test::temp_dir("sweep-failed-out");
  const SweepOutcome o = run_sweep(scene, out.string(), false);
  const auto rows = csv_rows(out / "results.csv");
  const int conv = col(rows[0], "converged");
  int failed_rows = 0;
  for (std::size_t i = 1; i < rows.size(); ++i) failed_rows += rows[i][conv] != "1";
  ASSERT_GT(failed_rows, 0);
  ASSERT_LT(failed_rows, int(rows.size()) - 1);
  const nlohmann::json meta = nlohmann::json::parse(read(out / "sweep.json"));
  EXPECT_EQ(meta["failed_samples"].get<int>(), failed_rows);
  int in_histogram = 0;
  for (const auto& [k, v] : meta["iterations_histogram"].items()) in_histogram += v.get<int>();
  EXPECT_EQ(in_histogram, int(rows.size()) - 1 - failed_rows);
  EXPECT_EQ(o.converged, in_histogram);
  const std::string svg = read(out / "workspace_xy.svg");
  EXPECT_NE(svg.find("class=\"failed\""), std::string::npos);
  EXPECT_NE(svg.find("not converged (" + std::to_string(failed_rows)), std::string::npos);
}
