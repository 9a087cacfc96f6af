// Reads a TUM trajectory and prints its ATE RMSE against itself (0) through the installed library.
#include <cstdio>
#include <unislam/core/trajectory.h>
#include <unislam/eval/trajectory_metrics.h>

int main(int argc, char** argv) {
  if (argc != 2) return 2;
  auto traj = unislam::read_trajectory(argv[1], unislam::TrajectoryFormat::kTum);
  unislam::eval::TrajectoryEvalOptions opt;
  opt.alignment = unislam::eval::Alignment::kNone;
  auto ate = traj ? unislam::eval::evaluate_trajectory(*traj, *traj, opt) : traj.status();
  if (!ate) return std::fprintf(stderr, "%s\n", ate.status().message().c_str()), 1;
  std::printf("%g\n", ate->ate_m.rmse);
}
