// An inverse control loop on the SoftRobots Finger through Tendril's public API: the scene is
// built in code around the Finger's mesh, and each control period asks the inverse model for the
// cable shortening that puts the fingertip's height on the next point of a path (thesis
// 3.22-3.27), warm-started from the period before. Then the forward model replays the shortenings
// found as one batch, and the tip must land on the path again.
//   finger_control PATH/TO/finger.vtk
#include <cmath>
#include <cstdio>
#include <numbers>
#include <vector>

#include <tendril/tendril.hpp>

namespace td = tendril::api;

// SoftRobots' Finger: mm, kg, s; E 18 MPa as in its inverse test scene, one cable, the tip.
td::SceneBuilder finger(const char* mesh, bool forward) {
  td::Cable cable;
  cable.name = "cable";
  cable.pull_point = td::Point{0, 12.5, 2.5};
  for (double x : {-17.5, -32.5, -47.5, -62.5, -77.5}) cable.points.push_back({x, 12.5, 2.5});
  cable.points.insert(cable.points.end(), {{-83.5, 12.5, 4.5}, {-85.5, 12.5, 6.5}, {-85.5, 12.5, 8.5}, {-83.5, 12.5, 10.5}});
  for (double x : {-77.5, -62.5, -47.5, -32.5, -17.5}) cable.points.push_back({x, 12.5, 12.5});
  cable.min_force = 0;
  cable.max_positive_disp = 15;
  if (forward) cable.value_type = td::Cable::Value::Displacement;  // imposed per sample by the batch
  td::Effector tip;
  tip.name = "tip";
  tip.point = {-103, 7.5, 7.5};
  tip.use_directions = {false, true, false};  // one cable controls one direction: the height
  td::SceneBuilder b;
  b.units("mm-kg-s").mesh_file(mesh).material(18000, 0.3).gravity({0, -9.81, 0});
  b.set("material.totalMass", 0.5).set("method", "large").set("epsilon", 0.0);
  b.fix_box({-15, 0, 0, 5, 10, 15}).add(cable).add(tip).task(forward ? td::Task::Forward : td::Task::Inverse);
  return b;
}

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: finger_control FINGER_MESH (scenes/finger/finger.vtk)\n");
    return 2;
  }
  try {
    const td::Model model(finger(argv[1], false).build());
    td::State state = model.make_state();

    // the path: the tip's height from rest up by 12 mm and back, 25 control periods
    const int periods = 25;
    int missed = 0;
    std::vector<double> goals, shortenings;
    std::printf("period  goal_y     tip_y      tension    shortening  iterations\n");
    for (int k = 0; k <= periods; ++k) {
      const double goal_y = 7.5 + 12.0 * std::sin(std::numbers::pi * k / periods);
      td::RowsX3 goal(1, 3);
      goal << -103, goal_y, 7.5;
      const td::Result r = td::solve_inverse(state, goal);
      const td::Sample s = r.last();
      std::printf("%6d  %8.4f  %9.4f  %9.4f  %10.4f  %10d%s\n", k, goal_y, s.effector()(0, 1), s.lambda()[0], s.delta()[0],
                  r.iterations(), s.reached() ? "" : "  (not reached)");
      if (!r.converged() || !s.reached()) ++missed;
      goals.push_back(goal_y);
      shortenings.push_back(s.delta()[0]);
    }
    std::printf("%d of %d goals reached\n", periods + 1 - missed, periods + 1);

    // the kinematic Jacobian of the last answer: tip motion per mm of cable (thesis 3.21)
    const Eigen::MatrixXd j = td::kinematic_jacobian(state);
    std::printf("d tip_y / d shortening at the last goal: %.4f\n", j(1, 0));

    // the forward model on the shortenings found, as one batch warm-started along the path
    td::BatchSpec batch;
    batch.task = td::Task::Forward;
    batch.actuators = {0};
    batch.values = Eigen::Map<const Eigen::VectorXd>(shortenings.data(), Eigen::Index(shortenings.size()));
    batch.chain_length = int(shortenings.size());
    const td::BatchResults out = td::run_batch(td::Model(finger(argv[1], true).build()), batch);
    double worst = 0;
    for (Eigen::Index k = 0; k < out.effector.rows(); ++k) worst = std::max(worst, std::abs(out.effector(k, 1) - goals[k]));
    std::printf("forward batch on those shortenings: %d of %d converged, tip within %.2g mm of the path\n",
                out.n_converged(), int(out.converged.size()), worst);
    return missed == 0 && out.n_converged() == int(out.converged.size()) && worst < 1e-4 ? 0 : 1;
  } catch (const td::Error& e) {
    std::fprintf(stderr, "tendril: %s\n", e.what());
    return 3;
  }
}
