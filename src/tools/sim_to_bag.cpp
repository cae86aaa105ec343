// sim_to_bag: the simulator (no ROS master) recorded straight into a bag for mcl_replay:
//   sim_to_bag --map maps/small.yaml --out run.bag [--route maps/small.route.yaml]
//              [--duration 30] [--odometry-noise none|gaussian|drift] [--seed 1] [--speed 2.0]
//              [--repeated-scan-stamps N] [--backward-odometry N]
// Topics: /scan, /odom, /tf_static (base_link -> laser), /reference (the truth per scan).
#include <cstdio>
#include <memory>
#include <string>

#include "bench_util.h"
#include "racecar_mcl/core/map_loader.h"
#include "racecar_mcl/ros/sim_bag.h"
#include "racecar_mcl/sim/simulation.h"

namespace racecar_mcl {
namespace {

int Run(int argc, char** argv) {
  const bench::Flags flags(argc, argv);
  flags.Check({"map", "route", "out", "duration", "odometry-noise", "seed", "speed",
               "repeated-scan-stamps", "backward-odometry"});
  if (!flags.Has("map") || !flags.Has("out")) {
    throw std::invalid_argument("--map and --out are required");
  }
  const std::string map = flags.Get("map", "");
  const std::string route = flags.Get("route", sim::RouteFileFor(map));
  sim::SimulationOptions o;
  o.odometry.condition = sim::ParseOdometryCondition(flags.Get("odometry-noise", "gaussian"));
  o.seed = static_cast<uint64_t>(flags.GetInt("seed", 1));
  o.speed = flags.GetDouble("speed", o.speed);
  auto grid = std::make_shared<const OccupancyGrid>(LoadMap(map));
  sim::Simulation simulation(grid, sim::LoadRoute(route), o);
  ros_glue::SimBagOptions b;
  b.duration = flags.GetDouble("duration", b.duration);
  b.repeated_scan_stamps = flags.GetInt("repeated-scan-stamps", 0);
  b.backward_odometry = flags.GetInt("backward-odometry", 0);
  const long scans = ros_glue::WriteSimulationBag(&simulation, flags.Get("out", ""), b);
  std::printf("sim_to_bag: %ld scans, %.1f s, %s odometry, seed %d -> %s\n", scans, b.duration,
              sim::ToString(o.odometry.condition), flags.GetInt("seed", 1),
              flags.Get("out", "").c_str());
  return 0;
}

}  // namespace
}  // namespace racecar_mcl

int main(int argc, char** argv) {
  return racecar_mcl::bench::Main("sim_to_bag", racecar_mcl::Run, argc, argv);
}
