// The command-line tool end to end: outputs of `tendril run`, and bad input turned into a
// clear message naming the file, line or field, with a non-zero exit.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <sys/wait.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "engine/mesh_gen/box_mesh.hpp"
#include "engine/output/write_msh.hpp"
#include "support/test_support.hpp"

namespace fs = std::filesystem;

namespace {

struct CliResult {
  int exit_code;
  std::string output;  // stdout and stderr together
};

CliResult run_cli(const std::string& args) {
  const fs::path log = tendril::test::temp_dir("cli-log") / "log.txt";
  const std::string cmd = std::string(TENDRIL_CLI) + " " + args + " > " + log.string() + " 2>&1";
  const int status = std::system(cmd.c_str());
  std::ifstream in(log);
  std::stringstream ss;
  ss << in.rdbuf();
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, ss.str()};
}

// A folder with a small box mesh and a scene whose `extra` lines are appended.
fs::path make_scene(const std::string& tag, const std::string& body) {
  const fs::path dir = tendril::test::temp_dir(tag);
  tendril::write_msh22((dir / "box.msh").string(), tendril::box_mesh({4, 1, 1}, {8, 2, 2}));
  tendril::test::write_text(dir / "scene.yaml", body);
  return dir;
}

const char* kGood =
    "mesh: box.msh\n"
    "material: {youngModulus: 1000, poissonRatio: 0.3, massDensity: 1}\n"
    "gravity: [0, 0, -1]\n"
    "fixed: [{box: [-0.1, -1, -1, 0.01, 2, 2]}]\n";

}  // namespace

TEST(Cli, RunWritesResults) {
  const fs::path dir = make_scene("cli-good", kGood);
  const CliResult r = run_cli("run " + (dir / "scene.yaml").string() + " --out " + (dir / "out").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  std::ifstream j(dir / "out" / "result.json");
  const nlohmann::json result = nlohmann::json::parse(j);
  EXPECT_TRUE(result["converged"].get<bool>());
  EXPECT_LT(result["residual"]["relative"].get<double>(), 1e-10);
  EXPECT_EQ(result["counts"]["nodes"].get<int>(), 9 * 3 * 3);
  EXPECT_TRUE(result["timings_seconds"].contains("factorize"));
  std::ifstream csv(dir / "out" / "displacements.csv");
  std::string header;
  std::getline(csv, header);
  EXPECT_EQ(header, "node,ux,uy,uz");
  int rows = 0;
  for (std::string line; std::getline(csv, line);) ++rows;
  EXPECT_EQ(rows, 81);
  EXPECT_TRUE(fs::exists(dir / "out" / "deformed.vtu"));
}

TEST(Cli, HelpExplainsEverySubcommand) {
  for (const char* args : {"--help", "run --help", "mesh box --help"}) {
    const CliResult r = run_cli(args);
    EXPECT_EQ(r.exit_code, 0) << args;
    EXPECT_NE(r.output.find("Usage"), std::string::npos) << args << "\n" << r.output;
  }
}

TEST(Cli, MeshBoxWritesAReadableMesh) {
  const fs::path dir = tendril::test::temp_dir("cli-mesh");
  const CliResult r = run_cli("mesh box --size 2 1 1 --cells 4 2 2 --out " + (dir / "b.msh").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("45 nodes, 96 tetrahedra"), std::string::npos) << r.output;
}

// Each bad input: exit code 1 (bad input) or 3 (solve failure) and a message naming the cause.
struct BadCase {
  const char* name;
  std::string scene;
  int exit_code;
  const char* message;
};

class CliBadInput : public ::testing::TestWithParam<BadCase> {};

TEST_P(CliBadInput, ClearErrorAndNonZeroExit) {
  const BadCase& c = GetParam();
  const fs::path dir = make_scene(std::string("cli-bad-") + c.name, c.scene);
  const CliResult r = run_cli("run " + (dir / "scene.yaml").string() + " --out " + (dir / "out").string());
  EXPECT_EQ(r.exit_code, c.exit_code) << r.output;
  EXPECT_NE(r.output.find(c.message), std::string::npos) << "expected '" << c.message << "' in:\n" << r.output;
}

INSTANTIATE_TEST_SUITE_P(
    Scenes, CliBadInput,
    ::testing::Values(
        BadCase{"unfixed", "mesh: box.msh\nmaterial: {youngModulus: 1000, poissonRatio: 0.3}\n", 1, "unfixed body"},
        BadCase{"nan_modulus",
                "mesh: box.msh\nmaterial: {youngModulus: .nan, poissonRatio: 0.3}\nfixed: [{box: [-1,-1,-1,0,2,2]}]\n", 1,
                "scene.yaml:2: material.youngModulus: must be a finite number"},
        BadCase{"negative_modulus",
                "mesh: box.msh\nmaterial: {youngModulus: -5, poissonRatio: 0.3}\nfixed: [{box: [-1,-1,-1,0,2,2]}]\n", 1,
                "material.youngModulus: must be positive"},
        BadCase{"poisson_half",
                "mesh: box.msh\nmaterial: {youngModulus: 5, poissonRatio: 0.5}\nfixed: [{box: [-1,-1,-1,0,2,2]}]\n", 1,
                "material.poissonRatio: must lie in (-1, 0.5)"},
        BadCase{"empty_box",
                "mesh: box.msh\nmaterial: {youngModulus: 5, poissonRatio: 0.3}\nfixed: [{box: [10,10,10,11,11,11]}]\n",
                1, "scene.yaml:3: fixed[0]: selects no node"},
        BadCase{"missing_mesh",
                "mesh: nowhere.msh\nmaterial: {youngModulus: 5, poissonRatio: 0.3}\nfixed: [{box: [-1,-1,-1,0,2,2]}]\n",
                1, "mesh file not found"},
        BadCase{"unknown_key", std::string(kGood) + "youngModulus: 3\n", 1, "scene.yaml:5: youngModulus: unknown key"},
        BadCase{"box_min_above_max",
                "mesh: box.msh\nmaterial: {youngModulus: 5, poissonRatio: 0.3}\nfixed: [{box: [1,-1,-1,0,2,2]}]\n", 1,
                "min above max"},
        BadCase{"yaml_syntax", "mesh: box.msh\nmaterial: {youngModulus: 5\n", 1, "YAML syntax error"},
        BadCase{"cable_min_above_max",
                std::string(kGood) + "task: forward\nactuators: [{name: c, type: cable, pullPoint: [5, 0.5, 0.5], "
                                     "points: [[3.5, 0.5, 0.5]], minForce: 5, maxForce: 1}]\n",
                1, "actuator 'c'): the force/pressure minimum is above its maximum"},
        BadCase{"nan_goal",
                std::string(kGood) + "task: inverse\nactuators: [{name: c, type: cable, pullPoint: [5, 0.5, 0.5], "
                                     "points: [[3.5, 0.5, 0.5]]}]\neffectors: [{name: tip, point: [3.9, 0.5, 0.5], "
                                     "effectorGoal: [.nan, 0, 0]}]\n",
                1, "effectors[0].effectorGoal[0]: must be a finite number"},
        BadCase{"point_far_outside",
                std::string(kGood) + "task: inverse\nactuators: [{name: c, type: cable, pullPoint: [5, 0.5, 0.5], "
                                     "points: [[3.5, 0.5, 0.5]]}]\neffectors: [{name: tip, point: [40, 0.5, 0.5]}]\n",
                1, "(effector 'tip'): point 0 (40.000000, 0.500000, 0.500000) lies outside the body"},
        BadCase{"value_outside_limits",
                std::string(kGood) + "task: forward\nactuators: [{name: c, type: cable, pullPoint: [5, 0.5, 0.5], "
                                     "points: [[3.5, 0.5, 0.5]], maxPositiveDisp: 1, valueType: displacement, value: 2}]\n",
                1, "the imposed displacement/volume growth 2.000000 lies outside its limits"},
        BadCase{"inverse_without_effectors",
                std::string(kGood) + "task: inverse\nactuators: [{name: c, type: cable, pullPoint: [5, 0.5, 0.5], "
                                     "points: [[3.5, 0.5, 0.5]]}]\n",
                1, "an inverse task needs effectors"},
        BadCase{"unknown_actuator_type",
                std::string(kGood) + "task: forward\nactuators: [{name: c, type: muscle}]\n", 1,
                "actuators[0].type: 'muscle' is not one of: cable, cavity"},
        BadCase{"newton_fails",
                "mesh: box.msh\nmaterial: {youngModulus: 1, poissonRatio: 0.3, massDensity: 1}\n"
                "gravity: [0, 0, -1]\nfixed: [{box: [-0.1, -1, -1, 0.01, 2, 2]}]\nsolver: {maxIterations: 2}\n",
                3, "Newton did not converge in 2 iterations"},
        BadCase{"overflowing_modulus",
                "mesh: box.msh\nmaterial: {youngModulus: 1.0e300, poissonRatio: 0.3}\nfixed: [{box: [-1,-1,-1,0,2,2]}]\n",
                1, "material.youngModulus (or a materials entry): the stiffness is too large"},
        BadCase{"overflowing_gravity",
                "mesh: box.msh\nmaterial: {youngModulus: 600, poissonRatio: 0.3, massDensity: 1}\n"
                "gravity: [0, 0, -1.0e308]\nfixed: [{box: [-1,-1,-1,0,2,2]}]\n",
                1, "gravity or loads: the external forces are too large"},
        BadCase{"comma_in_name",
                "mesh: box.msh\nmaterial: {youngModulus: 600, poissonRatio: 0.3}\nfixed: [{box: [-1,-1,-1,0,2,2]}]\n"
                "task: forward\nactuators: [{name: 'a,b', type: cable, pullPoint: [-1, 0.5, 0.5], points: [[3.9, 0.5, 0.5]], "
                "valueType: force, value: 1}]\n",
                1, "actuators[0].name: 'a,b' contains a character that CSV headers"},
        BadCase{"non_utf8_name",
                "mesh: box.msh\nmaterial: {youngModulus: 600, poissonRatio: 0.3}\nfixed: [{box: [-1,-1,-1,0,2,2]}]\n"
                "task: forward\neffectors: [{name: tip\xff"
                ", point: [3.9, 0.5, 0.5]}]\n",
                1, "effectors[0].name: is not valid UTF-8"},
        BadCase{"huge_value_truncated",
                "mesh: box.msh\nmaterial: {youngModulus: " + std::string(200000, '7') + "x, poissonRatio: 0.3}\n"
                "fixed: [{box: [-1,-1,-1,0,2,2]}]\n",
                1, "... (200001 characters)"},
        BadCase{"duplicate_key",
                "mesh: box.msh\nmaterial: {youngModulus: 600, poissonRatio: 0.3}\nfixed: [{box: [-1,-1,-1,0,2,2]}]\n"
                "material: {youngModulus: -5, poissonRatio: 0.3}\n",
                1, "scene.yaml:4: material: duplicate key (first given on line 2)"},
        BadCase{"duplicate_nested_key",
                "mesh: box.msh\nmaterial: {youngModulus: 600, poissonRatio: 0.3, youngModulus: -5}\n"
                "fixed: [{box: [-1,-1,-1,0,2,2]}]\n",
                1, "scene.yaml:2: material.youngModulus: duplicate key"},
        BadCase{"second_document",
                "mesh: box.msh\nmaterial: {youngModulus: 600, poissonRatio: 0.3}\nfixed: [{box: [-1,-1,-1,0,2,2]}]\n"
                "---\ntask: inverse\n",
                1, "a second YAML document"},
        BadCase{"value_type_without_value",
                "mesh: box.msh\nmaterial: {youngModulus: 600, poissonRatio: 0.3}\nfixed: [{box: [-1,-1,-1,0,2,2]}]\n"
                "task: forward\nactuators: [{name: c, type: cable, pullPoint: [-1, 0.5, 0.5], points: [[3.9, 0.5, 0.5]], "
                "valueType: force}]\n",
                1, "valueType: needs a value"},
        BadCase{"null_value",
                "mesh: box.msh\nmaterial: {youngModulus: 600, poissonRatio: 0.3}\nfixed: [{box: [-1,-1,-1,0,2,2]}]\n"
                "task: forward\nactuators: [{name: c, type: cable, pullPoint: [-1, 0.5, 0.5], points: [[3.9, 0.5, 0.5]], "
                "valueType: force, value: null}]\n",
                1, "valueType: needs a value"}),
    [](const auto& info) { return std::string(info.param.name); });

// Scene paths that are not regular files: a directory and a FIFO (which would block in open()
// forever) are refused at once with exit 1; a mesh that is a directory likewise.
TEST(Cli, NonRegularFilesAreRefused) {
  const fs::path dir = make_scene("cli-nonregular", kGood);
  const CliResult d = run_cli("run " + dir.string() + " --out " + (dir / "out").string());
  EXPECT_EQ(d.exit_code, 1) << d.output;
  EXPECT_NE(d.output.find("is a directory"), std::string::npos) << d.output;
  const fs::path fifo = dir / "fifo.yaml";
  ASSERT_EQ(mkfifo(fifo.c_str(), 0600), 0);
  const CliResult f = run_cli("run " + fifo.string() + " --out " + (dir / "out").string());
  EXPECT_EQ(f.exit_code, 1) << f.output;
  EXPECT_NE(f.output.find("not a regular file"), std::string::npos) << f.output;
  fs::create_directory(dir / "meshdir.msh");
  tendril::test::write_text(dir / "m.yaml", "mesh: meshdir.msh\nmaterial: {youngModulus: 1, poissonRatio: 0.3}\n");
  const CliResult m = run_cli("run " + (dir / "m.yaml").string() + " --out " + (dir / "out").string());
  EXPECT_EQ(m.exit_code, 1) << m.output;
  EXPECT_NE(m.output.find("m.yaml:1: mesh: not a regular file"), std::string::npos) << m.output;
}

// Warnings go to stderr, results to stdout: a scene that warns (gravity without mass) prints
// the warning on stderr only.
TEST(Cli, WarningsGoToStderr) {
  const fs::path dir = make_scene("cli-stderr", "mesh: box.msh\nmaterial: {youngModulus: 1000, poissonRatio: 0.3}\n"
                                                "gravity: [0, 0, -1]\nfixed: [{box: [-0.1, -1, -1, 0.01, 2, 2]}]\n");
  const std::string out = (dir / "stdout.txt").string(), err = (dir / "stderr.txt").string();
  const std::string cmd = std::string(TENDRIL_CLI) + " run " + (dir / "scene.yaml").string() + " --out " +
                          (dir / "out").string() + " > " + out + " 2> " + err;
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  auto read = [](const std::string& p) {
    std::ifstream in(p);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  };
  EXPECT_NE(read(err).find("no weight"), std::string::npos) << read(err);
  EXPECT_EQ(read(out).find("no weight"), std::string::npos) << read(out);
  EXPECT_NE(read(out).find("converged"), std::string::npos) << read(out);
}

// An inverse run prints the actuation it found and writes the constraint results; an
// unreachable goal is not an error: exit 0, a flagged status and a warning.
TEST(Cli, InverseRunPrintsActuationAndFlagsUnreachableGoals) {
  const std::string scene = std::string(kGood) +
                            "task: inverse\nepsilon: 0\nactuators: [{name: c, type: cable, pullPoint: [-40, 0.5, 0.9], "
                            "points: [[0.5, 0.5, 0.9], [2, 0.5, 0.9], [3.8, 0.5, 0.9]], maxPositiveDisp: 0.002}]\n"
                            "effectors: [{name: tip, point: [3.9, 0.5, 0.5], useDirections: [0, 0, 1], "
                            "trajectory: [[3.9, 0.5, 0.52], [3.9, 0.5, 3.0]]}]\n";
  const fs::path dir = make_scene("cli-inverse", scene);
  const CliResult r = run_cli("run " + (dir / "scene.yaml").string() + " --out " + (dir / "out").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("c: lambda"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("goals not reached"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("c at maxPositiveDisp 0.002"), std::string::npos) << r.output;
  std::ifstream j(dir / "out" / "result.json");
  const nlohmann::json result = nlohmann::json::parse(j);
  EXPECT_EQ(result["task"], "inverse");
  EXPECT_FALSE(result["goals_reached"].get<bool>());
  EXPECT_NEAR(result["actuators"][0]["delta"].get<double>(), 0.002, 1e-9);  // stroke limit active
  EXPECT_EQ(result["actuators"][0]["limit"], "maxPositiveDisp");
  ASSERT_EQ(result["goals"].size(), 2u);
  EXPECT_FALSE(result["goals"][1]["reached"].get<bool>());
  EXPECT_GT(result["goals"][1]["error"].get<double>(), result["goal_tolerance"]["value"].get<double>());
  EXPECT_EQ(result["qp_status"], "optimal");
  // the relative residual is recomputed from the terms the file gives
  const auto& res = result["residual"];
  const double denom = std::max({res["f_ext"].get<double>(), res["f_int"].get<double>(), res["h_lambda"].get<double>(),
                                 res["reference"].get<double>()});
  EXPECT_NEAR(res["relative"].get<double>(), res["force_residual"].get<double>() / denom,
              1e-12 * res["relative"].get<double>());
  EXPECT_TRUE(result["W"].contains("W_ea"));
  EXPECT_TRUE(fs::exists(dir / "out" / "trajectory.csv"));
}

TEST(Cli, MeshWithNoTetrahedraIsAnError) {
  const fs::path dir = make_scene("cli-notets", kGood);
  tendril::test::write_text(dir / "box.msh",
                            "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Nodes\n3\n1 0 0 0\n2 1 0 0\n3 0 1 0\n$EndNodes\n"
                            "$Elements\n1\n1 2 2 0 0 1 2 3\n$EndElements\n");
  const CliResult r = run_cli("run " + (dir / "scene.yaml").string() + " --out " + (dir / "out").string());
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("box.msh"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("no 4-node tetrahedra"), std::string::npos) << r.output;
}

// mode: steps writes one .vtu per step and a .pvd series, and exits 0 (the real-time scheme
// is not iterated to equilibrium, which result.json says).
TEST(Cli, StepsModeWritesASeries) {
  const fs::path dir = make_scene("cli-steps", std::string(kGood) + "mode: steps\nsteps: 3\n");
  const CliResult r = run_cli("run " + (dir / "scene.yaml").string() + " --out " + (dir / "out").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (int k = 1; k <= 3; ++k) EXPECT_TRUE(fs::exists(dir / "out" / "steps" / ("step_000" + std::to_string(k) + ".vtu")));
  std::ifstream pvd(dir / "out" / "steps.pvd");
  std::stringstream ss;
  ss << pvd.rdbuf();
  int datasets = 0;
  for (std::size_t p = ss.str().find("<DataSet"); p != std::string::npos; p = ss.str().find("<DataSet", p + 1)) ++datasets;
  EXPECT_EQ(datasets, 3);
  std::ifstream j(dir / "out" / "result.json");
  const nlohmann::json result = nlohmann::json::parse(j);
  EXPECT_EQ(result["mode"], "steps");
  EXPECT_EQ(result["iterations"].get<int>(), 3);
}

// result.json's residual block gives every term of the relative residual, so it can be recomputed
// from the file; with a prescribed motion the `reference` term (the force right after the motion
// is imposed) is written and is the largest of the four, so it sets the scale.
TEST(Cli, ResidualIsRecomputableFromResultJson) {
  const fs::path dir = make_scene("cli-residual",
                                  "mesh: box.msh\n"
                                  "material: {youngModulus: 1000, poissonRatio: 0.3}\n"
                                  "fixed: [{box: [-0.1, -1, -1, 0.01, 2, 2]}, {box: [3.99, -1, -1, 4.1, 2, 2], "
                                  "displacement: [0, 0, 0.3]}]\n");
  const CliResult r = run_cli("run " + (dir / "scene.yaml").string() + " --out " + (dir / "out").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  std::ifstream j(dir / "out" / "result.json");
  const nlohmann::json res = nlohmann::json::parse(j)["residual"];
  const double f_ext = res["f_ext"], f_int = res["f_int"], h = res["h_lambda"], ref = res["reference"];
  EXPECT_GT(ref, f_int);
  EXPECT_GT(ref, f_ext);
  EXPECT_NEAR(res["relative"].get<double>(), res["force_residual"].get<double>() / std::max({f_ext, f_int, h, ref}),
              1e-12 * res["relative"].get<double>());
  EXPECT_NE(res["definition"].get<std::string>().find("reference"), std::string::npos);
}

// Under-constrained bodies are refused at load (exit 1, naming `fixed` and how many rigid
// motions are left): one node fixed (3 rotations free), a face held only along x (3 free), and a
// tetrahedron floating beside a clamped body (6 free). A mesh node that no tetrahedron uses is
// ignored with a note, and the run converges.
TEST(Cli, RigidMotionsLeftFreeAreRefused) {
  struct Case {
    const char* name;
    std::string fixed;
    bool floating;
    const char* message;
  };
  const Case cases[] = {
      {"one-node", "fixed: [{nodes: [0]}]\n", false, "leave 3 of its 6 rigid motions free"},
      {"x-only", "fixed: [{box: [-0.1, -1, -1, 0.01, 2, 2], axes: [x]}]\n", false, "leave 3 of its 6 rigid motions free"},
      {"floating", "fixed: [{box: [-0.1, -1, -1, 0.01, 2, 2]}]\n", true, "part 1 of the mesh (4 nodes"},
  };
  for (const Case& c : cases) {
    const fs::path dir = tendril::test::temp_dir(std::string("cli-rigid-") + c.name);
    tendril::TetMesh mesh = tendril::box_mesh({4, 1, 1}, {8, 2, 2});
    if (c.floating) {
      const int32_t b = int32_t(mesh.n_nodes());
      for (double v : {10.0, 0.0, 0.0, 11.0, 0.0, 0.0, 10.0, 1.0, 0.0, 10.0, 0.0, 1.0}) mesh.nodes.push_back(v);
      for (int k = 0; k < 4; ++k) mesh.tets.push_back(b + k);
      mesh.region.push_back(0);
    }
    tendril::write_msh22((dir / "box.msh").string(), mesh);
    tendril::test::write_text(dir / "scene.yaml", "mesh: box.msh\nmaterial: {youngModulus: 1000, poissonRatio: 0.3}\n" + c.fixed);
    const CliResult r = run_cli("run " + (dir / "scene.yaml").string() + " --out " + (dir / "out").string());
    EXPECT_EQ(r.exit_code, 1) << c.name << "\n" << r.output;
    EXPECT_NE(r.output.find("fixed:"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find(c.message), std::string::npos) << c.name << "\n" << r.output;
  }
  const fs::path dir = tendril::test::temp_dir("cli-unused-node");
  tendril::TetMesh mesh = tendril::box_mesh({4, 1, 1}, {8, 2, 2});
  for (double v : {20.0, 20.0, 20.0}) mesh.nodes.push_back(v);
  tendril::write_msh22((dir / "box.msh").string(), mesh);
  tendril::test::write_text(dir / "scene.yaml", std::string(kGood));
  const CliResult r = run_cli("run " + (dir / "scene.yaml").string() + " --out " + (dir / "out").string());
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("1 mesh node(s) are used by no tetrahedron"), std::string::npos) << r.output;
}

// sweep --out naming a file, and a sweep.json that is valid JSON but not Tendril's (an array):
// clear errors with exit 1, where both were internal errors (exit 4).
TEST(Cli, SweepOutputFolderMistakes) {
  const fs::path dir = tendril::test::temp_dir("cli-sweep-out");
  const std::string scene = tendril::test::source_path("scenes/finger/workspace.yaml");
  tendril::test::write_text(dir / "a-file", "x");
  const CliResult f = run_cli("sweep " + scene + " --out " + (dir / "a-file").string());
  EXPECT_EQ(f.exit_code, 1) << f.output;
  EXPECT_NE(f.output.find("--out names a file"), std::string::npos) << f.output;
  fs::create_directory(dir / "o");
  tendril::test::write_text(dir / "o" / "sweep.json", "[1, 2, 3]");
  const CliResult a = run_cli("sweep " + scene + " --out " + (dir / "o").string());
  EXPECT_EQ(a.exit_code, 1) << a.output;
  EXPECT_NE(a.output.find("not a Tendril sweep.json"), std::string::npos) << a.output;
}
