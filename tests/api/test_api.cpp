// The public C++ API (include/tendril/): scenes built in code or from arrays give the file's
// answer bitwise; per-call inputs give the answer of the scene that states them; results are
// views of the engine's storage; batches equal sequential solves; errors are one type naming
// the input at fault.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>
#include <thread>

#include "engine/mesh_io/read_mesh.hpp"
#include "engine/state.hpp"
#include "engine/tasks/dynamic_task.hpp"
#include "support/test_support.hpp"
#include "tendril/tendril.hpp"

namespace td = tendril::api;
using tendril::test::source_path;

namespace {

std::string read_text(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// scenes/finger/finger.yaml (forward, cable shortened 10 mm), built in code.
td::SceneBuilder finger_forward_builder(double shortening = 10) {
  td::Cable cable;
  cable.name = "cable";
  cable.pull_point = td::Point{0, 12.5, 2.5};
  cable.points = {{-17.5, 12.5, 2.5}, {-32.5, 12.5, 2.5}, {-47.5, 12.5, 2.5}, {-62.5, 12.5, 2.5}, {-77.5, 12.5, 2.5},
                  {-85.5, 12.5, 6.5}, {-85.5, 12.5, 8.5}, {-83.5, 12.5, 4.5}, {-83.5, 12.5, 10.5},
                  {-77.5, 12.5, 12.5}, {-62.5, 12.5, 12.5}, {-47.5, 12.5, 12.5}, {-32.5, 12.5, 12.5}, {-17.5, 12.5, 12.5}};
  cable.min_force = 0;
  cable.value_type = td::Cable::Value::Displacement;
  cable.value = shortening;
  td::Effector tip;
  tip.name = "tip";
  tip.point = {-103, 7.5, 7.5};
  td::SceneBuilder b;
  b.units("mm-kg-s").mesh_file(source_path("scenes/finger/finger.vtk")).material(600, 0.45).gravity({0, -9810, 0});
  b.set("material.totalMass", 0.075).set("formulation", "corotational").set("method", "large");
  b.set("solver.linear", "cholmod").set("solver.tolerance", 1e-10).set("solver.maxIterations", int64_t(100));
  b.fix_box({-15, 0, 0, 5, 10, 15}).add(cable).add(tip).task(td::Task::Forward);
  return b;
}

// The Finger of the inverse test scene (E 18 MPa), the tip's height controlled, a sensor under it.
std::string finger_inverse_text(const std::string& extra_effector, const std::string& extra_sensor) {
  return "units: mm-kg-s\n"
         "mesh: " + source_path("scenes/finger/finger.vtk") + "\n"
         "material: {youngModulus: 18000, poissonRatio: 0.3, totalMass: 0.5}\n"
         "gravity: [0, -9.81, 0]\n"
         "fixed: [{box: [-15, 0, 0, 5, 10, 15]}]\n"
         "method: large\n"
         "actuators:\n"
         "  - {name: cable, type: cable, pullPoint: [0, 12.5, 2.5], minForce: 0, maxPositiveDisp: 15,\n"
         "     points: [[-17.5, 12.5, 2.5], [-32.5, 12.5, 2.5], [-47.5, 12.5, 2.5], [-62.5, 12.5, 2.5], [-77.5, 12.5, 2.5],\n"
         "              [-83.5, 12.5, 4.5], [-85.5, 12.5, 6.5], [-85.5, 12.5, 8.5], [-83.5, 12.5, 10.5],\n"
         "              [-77.5, 12.5, 12.5], [-62.5, 12.5, 12.5], [-47.5, 12.5, 12.5], [-32.5, 12.5, 12.5], [-17.5, 12.5, 12.5]]}\n"
         "effectors:\n"
         "  - {name: tip, point: [-103, 7.5, 7.5], useDirections: [0, 1, 0]" + extra_effector + "}\n"
         "sensors:\n"
         "  - {name: underside, type: length, points: [[-20, 1, 7.5], [-50, 1, 7.5], [-80, 1, 7.5], [-95, 2, 7.5]]" +
         extra_sensor + "}\n"
         "epsilon: 0\n"
         "task: inverse\n";
}

void expect_bitwise(const td::State& a, const td::State& b) {
  ASSERT_EQ(a.displacement().rows(), b.displacement().rows());
  for (Eigen::Index i = 0; i < a.displacement().size(); ++i)
    ASSERT_EQ(a.displacement().data()[i], b.displacement().data()[i]) << "entry " << i;
  ASSERT_EQ(a.lambda().size(), b.lambda().size());
  for (Eigen::Index i = 0; i < a.lambda().size(); ++i) ASSERT_EQ(a.lambda()[i], b.lambda()[i]);
}


}  // namespace

namespace {
td::Error::Kind kind_thrown(const std::function<void()>& f, std::string& message) {
  try {
    f();
  } catch (const td::Error& e) {
    message = e.what();
    return e.kind();
  } catch (const std::exception& e) {
    ADD_FAILURE() << "not a tendril::api::Error: " << e.what();
  }
  ADD_FAILURE() << "nothing thrown";
  return td::Error::Kind::Internal;
}
}  // namespace

// The scene built in code is the file's scene: the same answer to the last bit.
TEST(PublicApi, SceneBuiltInCodeSolvesLikeTheFile) {
  const td::Model file(td::Scene::load(source_path("scenes/finger/finger.yaml")));
  const td::Model code(finger_forward_builder().build());
  td::State a = file.make_state(), b = code.make_state();
  const td::Result ra = td::solve(a), rb = td::solve(b);
  ASSERT_TRUE(ra.converged()) << ra.status();
  EXPECT_EQ(ra.status(), rb.status());
  EXPECT_EQ(ra.iterations(), rb.iterations());
  expect_bitwise(a, b);
  EXPECT_GT(a.displacement().cwiseAbs().maxCoeff(), 5.0);  // the tip moved millimetres: not a trivial answer
}

// A mesh handed over as arrays (here the Finger's, read by the engine's reader) builds the same Model.
TEST(PublicApi, MeshFromArraysSolvesLikeTheMeshFile) {
  const tendril::TetMesh mesh = tendril::read_tet_mesh(source_path("scenes/finger/finger.vtk"));
  const td::RowsX3 nodes = Eigen::Map<const td::RowsX3>(mesh.nodes.data(), Eigen::Index(mesh.n_nodes()), 3);
  const td::TetsX4 tets = Eigen::Map<const td::TetsX4>(mesh.tets.data(), Eigen::Index(mesh.n_tets()), 4);
  td::SceneBuilder b = finger_forward_builder();
  b.mesh(nodes, tets);
  EXPECT_EQ(b.text().find("\"mesh\""), std::string::npos);
  const td::Model arrays(b.build());
  const td::Model file(finger_forward_builder().build());
  EXPECT_EQ(arrays.n_tets(), file.n_tets());
  td::State a = arrays.make_state(), f = file.make_state();
  ASSERT_TRUE(td::solve(a).converged());
  td::solve(f);
  expect_bitwise(a, f);
}

// Goals, imposed values and sensor lengths given per call equal the scene that states them.
TEST(PublicApi, PerCallInputsEqualTheSceneThatStatesThem) {
  // inverse toward a goal given in code vs the scene's effectorGoal
  const td::Model open(td::Scene::parse(finger_inverse_text("", "")));
  const td::Model stated(td::Scene::parse(finger_inverse_text(", effectorGoal: [-110, 12, 7.5]", "")));
  td::State a = open.make_state(), s = stated.make_state();
  td::RowsX3 goal(1, 3);
  goal << -110, 12, 7.5;
  const td::Result ra = td::solve_inverse(a, goal);
  const td::Result rs = td::solve(s);
  ASSERT_TRUE(ra.converged() && ra.goals_reached()) << ra.status();
  expect_bitwise(a, s);
  EXPECT_NEAR(ra.last().effector()(0, 1), 12.0, 1e-6);
  const double length = ra.last().sensor()[0];

  // forward kinematics from that sensor length, given in code vs the scene's targetLength
  std::ostringstream target;
  target.precision(17);
  target << ", targetLength: " << length;
  const td::Model fk_stated(td::Scene::parse(finger_inverse_text("", target.str())));
  td::State f = open.make_state(), g = fk_stated.make_state();
  Eigen::VectorXd lengths(1);
  lengths << length;
  const td::Result rf = td::solve_forward_kinematics(f, lengths);
  const td::Result rg = td::solve(g, td::Task::ForwardKinematics);
  ASSERT_TRUE(rf.converged()) << rf.status();
  expect_bitwise(f, g);
  // and it lands where the inverse answer was (thesis 3.28; 1e-6 of the body size)
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(rf.last().effector()(0, k), ra.last().effector()(0, k), 1e-6 * open.length_scale());

  // forward with a shortening imposed in code against the scene that states it
  const td::Model fwd(finger_forward_builder().build());
  td::State h = fwd.make_state();
  Eigen::VectorXd values(1);
  values << 4.0;
  const td::Result rh = td::solve_forward(h, values);
  ASSERT_TRUE(rh.converged());
  const td::Model stated4(finger_forward_builder(4.0).build());
  td::State k = stated4.make_state();
  td::solve(k);
  expect_bitwise(h, k);
}

// Results are views of the engine's storage, not copies; W's blocks are W's.
TEST(PublicApi, ArraysAreViewsOfTheEnginesStorage) {
  const td::Model model(td::Scene::parse(finger_inverse_text(", effectorGoal: [-110, 10, 7.5]", "")));
  td::State st = model.make_state();
  EXPECT_EQ(st.displacement().data(), st.engine().u.data());
  EXPECT_EQ(st.lambda().data(), st.engine().lambda.data());
  const td::Result r = td::solve(st);
  ASSERT_TRUE(r.converged());
  EXPECT_EQ(r.compliance().data(), r.engine().w.data());
  EXPECT_EQ(r.last().effector().data(), r.engine().samples.back().effector.front().data());
  EXPECT_EQ(r.compliance().rows(), 3 + 1 + 1);
  EXPECT_EQ(r.w_aa()(0, 0), r.compliance()(3, 3));
  EXPECT_EQ(r.w_ea()(1, 0), r.compliance()(1, 3));
  EXPECT_EQ(r.w_sa()(0, 0), r.compliance()(4, 3));
  EXPECT_GT(r.w_aa()(0, 0), 0.0);  // a compliance: positive on the diagonal
  // the kinematic Jacobian's height row is W_ea W_aa^-1's
  const Eigen::MatrixXd j = td::kinematic_jacobian(st);
  EXPECT_NEAR(j(1, 0), r.w_ea()(1, 0) / r.w_aa()(0, 0), 1e-12 * std::abs(j(1, 0)));
}

// A batch equals the same solves made one by one on fresh States, on any thread count.
TEST(PublicApi, BatchEqualsSequentialSolves) {
  const td::Model model(finger_forward_builder().build());
  td::BatchSpec spec;
  spec.task = td::Task::Forward;
  spec.actuators = {0};
  spec.values.resize(6, 1);
  spec.values << 1, 3, 5, 7, 9, 11;
  spec.chain_length = 3;
  spec.threads = 1;
  const td::BatchResults one = td::run_batch(model, spec);
  spec.threads = 2;
  const td::BatchResults two = td::run_batch(model, spec);
  ASSERT_EQ(one.n_converged(), 6);
  EXPECT_EQ(one.effector, two.effector);
  EXPECT_EQ(one.lambda, two.lambda);
  // chains of one sample: each is a cold solve, equal to a fresh State's
  spec.chain_length = 1;
  const td::BatchResults cold = td::run_batch(model, spec);
  for (int s = 0; s < 6; ++s) {
    td::State st = model.make_state();
    Eigen::VectorXd v(1);
    v << spec.values(s, 0);
    const td::Result r = td::solve_forward(st, v);
    ASSERT_TRUE(r.converged());
    for (int k = 0; k < 3; ++k) EXPECT_EQ(cold.effector(s, k), r.last().effector()(0, k)) << "sample " << s;
    EXPECT_EQ(cold.lambda(s, 0), r.last().lambda()[0]);
    // warm-started chains converge to the same equilibria within the tolerances
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(one.effector(s, k), cold.effector(s, k), 1e-6);
  }
}

// A State keeps its Model alive; reset() gives a fresh State's run back.
TEST(PublicApi, StateOutlivesItsModelHandleAndResets) {
  std::unique_ptr<td::State> st;
  {
    const td::Model model(finger_forward_builder().build());
    st = std::make_unique<td::State>(model);
  }
  const td::Result r1 = td::solve(*st);
  ASSERT_TRUE(r1.converged());
  const td::RowsX3 u1 = st->displacement();
  st->reset();
  EXPECT_EQ(st->displacement().cwiseAbs().maxCoeff(), 0.0);
  td::solve(*st);
  EXPECT_EQ(td::RowsX3(st->displacement()), u1);
}

// Errors: one type, a kind, and a message naming the input at fault.
TEST(PublicApi, ErrorsNameTheInputAtFault) {
  std::string msg;
  // a scene field, through the file's validation
  td::SceneBuilder b = finger_forward_builder();
  b.material(600, 0.7);
  EXPECT_EQ(kind_thrown([&] { b.build(); }, msg), td::Error::Kind::Input);
  EXPECT_NE(msg.find("poissonRatio"), std::string::npos) << msg;
  // an unknown key
  td::SceneBuilder c = finger_forward_builder();
  c.set("solver.tolerence", 1e-9);
  EXPECT_EQ(kind_thrown([&] { c.build(); }, msg), td::Error::Kind::Input);
  EXPECT_NE(msg.find("tolerence"), std::string::npos) << msg;
  // mesh arrays: an index out of range, named by its position
  td::RowsX3 nodes(4, 3);
  nodes << 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1;
  td::TetsX4 tets(1, 4);
  tets << 0, 1, 2, 7;
  EXPECT_EQ(kind_thrown([&] { td::Scene::parse("material: {youngModulus: 1, poissonRatio: 0.3}\nfixed: [{nodes: [0, 1, 2]}]\n",
                                               nodes, tets); }, msg),
            td::Error::Kind::Input);
  EXPECT_NE(msg.find("tets[0][3]"), std::string::npos) << msg;
  // a mesh given twice
  tets(0, 3) = 3;
  EXPECT_EQ(kind_thrown([&] { td::Scene::parse("mesh: a.vtk\nmaterial: {youngModulus: 1, poissonRatio: 0.3}\n", nodes, tets); }, msg),
            td::Error::Kind::Input);
  EXPECT_NE(msg.find("mesh"), std::string::npos) << msg;
  // names, shapes and values of per-call inputs
  const td::Model model(finger_forward_builder().build());
  td::State st = model.make_state();
  EXPECT_EQ(kind_thrown([&] { model.actuator("cabel"); }, msg), td::Error::Kind::Usage);
  EXPECT_NE(msg.find("cabel"), std::string::npos);
  EXPECT_NE(msg.find("cable"), std::string::npos) << msg;  // and lists the names there are
  EXPECT_EQ(kind_thrown([&] { td::solve_forward(st, Eigen::VectorXd::Zero(2)); }, msg), td::Error::Kind::Input);
  EXPECT_NE(msg.find("2 values for 1 actuators"), std::string::npos) << msg;
  EXPECT_EQ(kind_thrown([&] { st.set_goal(0, {NAN, 0, 0}); }, msg), td::Error::Kind::Input);
  td::RowsX3 u = td::RowsX3::Zero(model.n_nodes(), 3);
  u(0, 0) = std::numeric_limits<double>::infinity();
  EXPECT_EQ(kind_thrown([&] { st.set_displacement(u); }, msg), td::Error::Kind::Input);
  // a fixed node's displacement is imposed, not set
  const td::Model cube(td::Scene::parse("material: {youngModulus: 1, poissonRatio: 0.3}\nfixed: [{nodes: [0, 1, 2]}]\n", nodes, tets));
  td::State cs = cube.make_state();
  td::RowsX3 v = td::RowsX3::Zero(4, 3);
  v(0, 2) = 0.1;
  EXPECT_EQ(kind_thrown([&] { cs.set_displacement(v); }, msg), td::Error::Kind::Input);
  EXPECT_NE(msg.find("node 0 is fixed along z"), std::string::npos) << msg;
  EXPECT_EQ(kind_thrown([&] { td::solve(cs, td::Task::Inverse); }, msg), td::Error::Kind::Usage);
}

// A per-call goal is one goal, even on a scene with a trajectory: the answer of the scene whose
// trajectory is that one goal; solve() without inputs still follows the trajectory.
TEST(PublicApi, PerCallGoalIsOneGoalOnAScenesTrajectory) {
  const std::string path = source_path("scenes/finger/inverse-test.yaml");
  std::string text = read_text(path);
  const std::string trajectory = "trajectory: [[-110, 7.5, 7.5], [-110, 10, 7.5], [-110, 15, 7.5]]";
  const std::size_t at = text.find(trajectory);
  ASSERT_NE(at, std::string::npos);
  text.replace(at, trajectory.size(), "effectorGoal: [-110, 10, 7.5]");
  const td::Model with_trajectory(td::Scene::load(path));
  const td::Model one_goal(td::Scene::parse(text, source_path("scenes/finger")));
  td::State a = with_trajectory.make_state(), b = one_goal.make_state(), c = with_trajectory.make_state();
  td::RowsX3 goal(1, 3);
  goal << -110, 10, 7.5;
  const td::Result ra = td::solve_inverse(a, goal);
  const td::Result rb = td::solve(b);
  EXPECT_EQ(ra.n_samples(), 1);
  ASSERT_TRUE(ra.converged() && ra.goals_reached()) << ra.status();
  expect_bitwise(a, b);
  EXPECT_EQ(td::solve(c).n_samples(), 3);
  // steps mode: stepsPerGoal (10) real-time steps toward the goal, ending near it
  td::State d = with_trajectory.make_state();
  const td::Result rd = td::solve_inverse(d, goal, td::Mode::Steps);
  EXPECT_EQ(rd.n_samples(), 10);
  EXPECT_NEAR(rd.last().effector()(0, 1), 10.0, 0.05);
}

// The public stages, called in order, take the steps mode's steps to the last bit; out of order
// they refuse.
TEST(PublicApi, StagesInOrderAreTheStepsModesSteps) {
  const std::string path = source_path("scenes/finger/inverse-test.yaml");
  std::string text = read_text(path);
  const std::size_t at = text.find("stepsPerGoal: 10");
  ASSERT_NE(at, std::string::npos);
  text.replace(at, 16, "stepsPerGoal: 3");
  const td::Model model(td::Scene::parse(text, source_path("scenes/finger")));
  td::RowsX3 goal(1, 3);
  goal << -110, 14, 7.5;
  td::State a = model.make_state(), b = model.make_state();
  const td::Result r = td::solve_inverse(a, goal, td::Mode::Steps);
  ASSERT_EQ(r.n_samples(), 3);
  b.set_goal(0, {-110, 14, 7.5});
  std::string msg;
  EXPECT_EQ(kind_thrown([&] { td::stages::evaluate(b); }, msg), td::Error::Kind::Usage);
  td::stages::begin(b, td::Task::Inverse);
  EXPECT_EQ(kind_thrown([&] { td::stages::free_motion(b); }, msg), td::Error::Kind::Usage);
  EXPECT_NE(msg.find("factorize"), std::string::npos) << msg;
  double residual = 0;
  for (int k = 0; k < 3; ++k) {
    residual = td::stages::evaluate(b);
    td::stages::factorize(b);
    td::stages::free_motion(b);
    td::stages::constraint_rows(b);
    td::stages::compliance(b);
    EXPECT_EQ(td::stages::qp(b), "optimal");
    td::stages::correction(b);
    // after the step: the residual the sample of step k reports
    residual = td::stages::evaluate(b);
    EXPECT_EQ(residual, r.sample(k).residual()) << "step " << k;
  }
  expect_bitwise(a, b);
  EXPECT_GT(b.lambda()[0], 100.0);  // the cable pulls
  // evaluate in the middle of a step (after qp, before correction) refuses
  td::stages::evaluate(b);
  td::stages::factorize(b);
  td::stages::free_motion(b);
  td::stages::constraint_rows(b);
  td::stages::compliance(b);
  td::stages::qp(b);
  EXPECT_EQ(kind_thrown([&] { td::stages::evaluate(b); }, msg), td::Error::Kind::Usage);
  // a goal set between steps is taken by the next step, as steps mode takes each step's goal
  td::stages::correction(b);
  b.set_goal(0, {-110, 9, 7.5});
  td::stages::evaluate(b);
  EXPECT_EQ(b.engine().goals[0][1], 9.0);
}

// A State moved from is empty: calls on it are Usage errors, never a crash; the one moved into works.
TEST(PublicApi, MovedFromStateRefusesCalls) {
  const td::Model model(finger_forward_builder().build());
  td::State a = model.make_state();
  td::State b = std::move(a);
  std::string msg;
  EXPECT_EQ(kind_thrown([&] { td::solve(a); }, msg), td::Error::Kind::Usage);
  EXPECT_NE(msg.find("moved from"), std::string::npos) << msg;
  EXPECT_EQ(kind_thrown([&] { a.displacement(); }, msg), td::Error::Kind::Usage);
  EXPECT_EQ(kind_thrown([&] { a.reset(); }, msg), td::Error::Kind::Usage);
  EXPECT_TRUE(td::solve(b).converged());
  std::vector<td::State> many;
  for (int i = 0; i < 3; ++i) many.push_back(model.make_state());  // States go into containers
  EXPECT_TRUE(td::solve(many[2]).converged());
  a = std::move(many[0]);  // a moved-from State can be moved into
  EXPECT_TRUE(td::solve(a).converged());
}

// The per-call inputs are checked before any is set; values for an actuator the inverse task
// finds are refused; the kinematic Jacobian needs a constrained solve on the State; the builder
// refuses non-finite numbers rather than writing them as absent keys.
TEST(PublicApi, InputsAreCheckedBeforeAnyIsSet) {
  std::string msg;
  // the Finger's scene with a second, force-controlled cable
  td::SceneBuilder b = finger_forward_builder();
  td::Cable second;
  second.name = "second";
  second.pull_point = td::Point{0, 12.5, 12.5};
  second.points = {{-17.5, 12.5, 12.5}, {-47.5, 12.5, 12.5}};
  second.value_type = td::Cable::Value::Force;
  b.add(second);
  const td::Model model(b.build());
  td::State st = model.make_state();
  Eigen::VectorXd values(2);
  values << 3.0, std::numeric_limits<double>::infinity();
  EXPECT_EQ(kind_thrown([&] { td::solve_forward(st, values); }, msg), td::Error::Kind::Input);
  EXPECT_NE(msg.find("'second' is infinite"), std::string::npos) << msg;
  EXPECT_TRUE(std::isnan(st.engine().imposed_override[0]));  // the first value was not set either

  const td::Model inverse(td::Scene::parse(finger_inverse_text(", effectorGoal: [-110, 10, 7.5]", "")));
  td::State iv = inverse.make_state();
  EXPECT_EQ(kind_thrown([&] { iv.set_actuation(0, 2.0); }, msg), td::Error::Kind::Input);
  EXPECT_NE(msg.find("no valueType"), std::string::npos) << msg;
  EXPECT_EQ(kind_thrown([&] { td::kinematic_jacobian(iv); }, msg), td::Error::Kind::Usage);
  ASSERT_TRUE(td::solve(iv).converged());
  EXPECT_GT(td::kinematic_jacobian(iv)(1, 0), 0.0);
  iv.reset();
  EXPECT_EQ(kind_thrown([&] { td::kinematic_jacobian(iv); }, msg), td::Error::Kind::Usage);

  td::SceneBuilder c = finger_forward_builder();
  td::Cable bad = second;
  bad.max_force = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(kind_thrown([&] { c.add(bad); }, msg), td::Error::Kind::Input);
  EXPECT_NE(msg.find("max_force is not finite"), std::string::npos) << msg;
  EXPECT_EQ(kind_thrown([&] { c.set("solver.tolerance", std::nan("")); }, msg), td::Error::Kind::Input);
  c.set("effectors", int64_t(3));
  EXPECT_EQ(kind_thrown([&] { c.add(td::Effector{}); }, msg), td::Error::Kind::Input);
  EXPECT_NE(msg.find("not a list"), std::string::npos) << msg;
}

// Materials in code: a stiffer region appended as a JSON entry and a hyperelastic base set key by
// key give the answers of the YAML that states them.
TEST(PublicApi, MaterialsBuiltInCodeEqualTheYaml) {
  td::SceneBuilder b = finger_forward_builder();
  b.append("materials", R"({"box": [-60, -1, -1, -40, 16, 16], "youngModulus": 2400})");
  std::string yaml = read_text(source_path("scenes/finger/finger.yaml"));
  const std::size_t at = yaml.find("gravity:");
  ASSERT_NE(at, std::string::npos);
  yaml.insert(at, "materials:\n  - {box: [-60, -1, -1, -40, 16, 16], youngModulus: 2400}\n");
  const td::Model code(b.build()), file(td::Scene::parse(yaml, source_path("scenes/finger")));
  td::State a = code.make_state(), f = file.make_state();
  ASSERT_TRUE(td::solve(a).converged());
  td::solve(f);
  expect_bitwise(a, f);
  // the region changed the answer: not the plain finger's
  const td::Model plain(finger_forward_builder().build());
  td::State p = plain.make_state();
  td::solve(p);
  EXPECT_GT((a.displacement() - p.displacement()).cwiseAbs().maxCoeff(), 0.1);

  td::SceneBuilder h = finger_forward_builder();
  h.material(600, 0.45);
  h.set("material.model", "neoHookean").set("material.youngModulus", 600.0).set("material.poissonRatio", 0.45);
  h.set("material.totalMass", 0.075);
  std::string hyper = read_text(source_path("scenes/finger/finger.yaml"));
  const std::string line = "material: {youngModulus: 600, poissonRatio: 0.45, totalMass: 0.075}";
  const std::size_t m = hyper.find(line);
  ASSERT_NE(m, std::string::npos);
  hyper.replace(m, line.size(), "material: {model: neoHookean, youngModulus: 600, poissonRatio: 0.45, totalMass: 0.075}");
  const td::Model hc(h.build()), hf(td::Scene::parse(hyper, source_path("scenes/finger")));
  td::State x = hc.make_state(), y = hf.make_state();
  ASSERT_TRUE(td::solve(x).converged());
  td::solve(y);
  expect_bitwise(x, y);
}
