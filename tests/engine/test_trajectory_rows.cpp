// trajectory.csv is written as the run goes: a dynamic run killed with SIGKILL midway keeps the
// header and every finished step's row, each equal to the same row of an uninterrupted run.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "support/test_support.hpp"

extern char** environ;

namespace fs = std::filesystem;
using namespace tendril;

namespace {

std::vector<std::string> lines(const fs::path& p) {
  std::ifstream in(p);
  std::vector<std::string> out;
  std::string l;
  while (std::getline(in, l)) out.push_back(l);
  return out;
}

// The bundled dynamic Finger with `steps` time steps, in its own folder.
std::string finger_dynamic(const std::string& tag, int steps) {
  std::ifstream in(test::source_path("scenes/finger/finger-dynamic.yaml"));
  std::string text((std::istreambuf_iterator<char>(in)), {});
  const std::string key = "steps: 1000";
  text.replace(text.find(key), key.size(), "steps: " + std::to_string(steps));
  const fs::path dir = test::temp_dir(tag);
  fs::copy_file(test::source_path("scenes/finger/finger.vtk"), dir / "finger.vtk", fs::copy_options::overwrite_existing);
  return test::write_text(dir / "scene.yaml", text);
}

}  // namespace

TEST(TrajectoryRows, AKilledDynamicRunKeepsEveryFinishedStep) {
  const std::string short_scene = finger_dynamic("traj-short", 300), long_scene = finger_dynamic("traj-long", 200000);
  const fs::path whole = test::temp_dir("traj-whole"), killed = test::temp_dir("traj-killed");
  ASSERT_EQ(std::system((std::string(TENDRIL_CLI) + " run " + short_scene + " --out " + whole.string() +
                         " -j 1 > /dev/null 2>&1").c_str()),
            0);
  const std::vector<std::string> ref = lines(whole / "trajectory.csv");
  ASSERT_EQ(ref.size(), 301u);

  const std::string cli = TENDRIL_CLI, out = killed.string();
  const char* argv[] = {cli.c_str(), "run", long_scene.c_str(), "--out", out.c_str(), "-j", "1", nullptr};
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 1, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&fa, 2, "/dev/null", O_WRONLY, 0);
  pid_t pid = -1;
  ASSERT_EQ(posix_spawn(&pid, cli.c_str(), &fa, nullptr, const_cast<char* const*>(argv), environ), 0);
  posix_spawn_file_actions_destroy(&fa);
  // kill it once 100 rows are on disk (200,000 steps take minutes: it is still running)
  const auto t0 = std::chrono::steady_clock::now();
  while (lines(killed / "trajectory.csv").size() < 101 && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(60))
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  ::kill(pid, SIGKILL);
  int status = 0;
  ASSERT_EQ(waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFSIGNALED(status)) << "the run finished before it was killed";
  const std::vector<std::string> got = lines(killed / "trajectory.csv");
  ASSERT_GE(got.size(), 101u);
  EXPECT_EQ(got[0], ref[0]);
  // every complete row equals the uninterrupted run's (the last line may be cut by the kill only
  // if a row was being written: rows are flushed whole, so it is complete or absent)
  const std::size_t n = std::min(got.size(), ref.size());
  for (std::size_t i = 1; i < n; ++i) ASSERT_EQ(got[i], ref[i]) << "row " << i;
  EXPECT_FALSE(fs::exists(killed / "result.json"));  // the run did not finish
}
