// map_scale_bench: what a map's size costs the localizer (issue #17): memory, start-up, update
// time while tracking, and the start of a global localization, with the localizer's core and
// the simulator (no ROS master) on one map and its route (`map_scale_bench --help`). Prints a
// summary and one JSON line.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include "bench_util.h"
#include "command_line.h"
#include "racecar_mcl/core/localizer_core.h"
#include "racecar_mcl/core/map_bundle_build.h"
#include "racecar_mcl/core/map_loader.h"
#include "racecar_mcl/core/tiled_lut.h"
#include "racecar_mcl/sim/simulation.h"

namespace racecar_mcl {
namespace {

/// A field of /proc/self/status in MiB ("VmHWM": peak resident set, "VmRSS": now); NaN when
/// the file or the field is missing.
double StatusMiB(const std::string& field) {
  std::ifstream in("/proc/self/status");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind(field + ":", 0) == 0) return std::stod(line.substr(field.size() + 1)) / 1024.0;
  }
  return std::nan("");
}

bool Updated(const core::UpdateResult& r) {
  return r.status == core::UpdateResult::Status::kUpdated;
}

int Bench(const tools::CommandLine& cli) {
  const double t_start = bench::Now();
  const std::string map = cli.Get<std::string>("map");
  const std::string map_name = map.substr(map.find_last_of('/') + 1);
  const int particles = cli.Get<int>("particles");
  const int global_particles = cli.Get<int>("global-particles");
  const double seconds = cli.Get<double>("seconds");
  if (particles < 1 || global_particles < 0 || !(seconds > 0.0)) {
    throw tools::UsageError("--particles >= 1, --global-particles >= 0 and --seconds > 0");
  }
  core::LocalizerOptions o;
  core::LoadLocalizerOptions(
      cli.Get<std::string>("params"),
      "{threads: " + std::to_string(cli.Get<int>("threads")) +
          ", particles: " + std::to_string(particles) +
          ", max_particles: 0, max_beams: " + std::to_string(cli.Get<int>("beams")) + "}",
      cli.Get<std::string>("set"), &o);
  // Start-up: the map file, then the raycaster and sensor model (the interim one first, as the
  // node does, when the raycaster is slow to build), then the first update.
  auto grid = std::make_shared<const core::OccupancyGrid>(core::LoadMap(map));
  const double t_loaded = bench::Now();
  core::BackgroundMapBuild build(grid, o.map, o.sensor, o.scan.max_range, /*interim=*/true);
  std::shared_ptr<const core::MapBundle> bundle = build.WaitAndTake();
  const double t_built = bench::Now();
  const std::string interim = bundle->interim ? bundle->method : "";
  const double interim_build_s = interim.empty() ? std::nan("") : build.built().front().seconds;
  double swap_s = std::nan("");  // from the start to the full raycaster's swap

  sim::SimulationOptions so;
  so.seed = 1;
  so.odometry.condition = sim::OdometryCondition::kGaussian;
  const std::string route = cli.Get<std::string>("route");
  sim::Simulation sim(grid, sim::LoadRoute(route.empty() ? sim::RouteFileFor(map) : route), so);
  const core::SensorOffset mount{static_cast<float>(so.laser_mount.x),
                                 static_cast<float>(so.laser_mount.y),
                                 static_cast<float>(so.laser_mount.theta)};
  core::LocalizerCore core(o);
  core.SetMap(bundle);
  if (bundle->interim) bundle = nullptr;  // the full one is still to come
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  cov.diagonal() << 0.04, 0.04, 0.01;
  std::string why;
  const core::Pose2 start = sim.truth();
  core.SetInitialPose(core::Pose2{start.x + 0.1, start.y - 0.1, start.theta + 0.05}, cov, &why);
  const double t_sim = bench::Now();  // the simulator's set-up is not the localizer's start-up
  double first_update_s = std::nan("");
  // Updates on the full raycaster; those with no ray from tiled_lut's source; on the interim.
  std::vector<double> ms, ms_tiled, ms_interim;
  const core::TiledLutRaycaster* tiled = nullptr;
  auto source_poses = [&tiled] { return tiled ? tiled->stats().source_poses : 0; };
  auto swap_in = [&](std::shared_ptr<const core::MapBundle> full) {
    bundle = std::move(full);
    core.SetMap(bundle);  // between two updates, as the node does
    tiled = dynamic_cast<const core::TiledLutRaycaster*>(bundle->caster.get());
    if (!interim.empty()) swap_s = bench::Now() - t_start;
  };
  if (bundle) swap_in(bundle);
  double worst_error = 0.0;
  int64_t updates = 0;
  while (sim.time() < seconds) {
    sim.Step();
    if (!sim.scan_due()) continue;
    if (!bundle) {
      if (auto full = build.Take()) swap_in(std::move(full));
    }
    const bool on_interim = !bundle;
    const int64_t source_before = source_poses();
    const double t0 = bench::Now();
    const core::UpdateResult r =
        core.ProcessScan({sim.scan_view(), mount, false, sim.odom_pose(), 100.0 + sim.time()});
    const double t1 = bench::Now();
    if (!Updated(r)) continue;
    if (updates++ == 0) first_update_s = t1 - t0;
    (on_interim ? ms_interim : ms).push_back((t1 - t0) * 1e3);
    if (source_poses() == source_before) ms_tiled.push_back((t1 - t0) * 1e3);
    const core::Pose2& e = core.estimate().mean;
    if (sim.time() > 2.0)
      worst_error = std::max(worst_error, std::hypot(e.x - sim.truth().x, e.y - sim.truth().y));
  }
  const double startup_s = (t_built - t_start) + first_update_s;
  (void)t_sim;
  const double rss_tracking = StatusMiB("VmHWM");
  if (!bundle) swap_in(build.WaitDoneAndTake());  // tracking ended on the interim one

  // Global localization: a second core on the same bundle (a running node's service call).
  double global_start_s = std::nan(""), global_correction_s = std::nan("");
  double global_error_m = std::nan("");  // [m] the estimate after the first correction
  if (global_particles > 0) {
    core::LocalizerOptions g = o;
    g.filter.max_particles = global_particles;
    g.filter.min_particles = std::min(g.filter.particles, global_particles);
    g.filter.threads = cli.Get<int>("global-threads");
    g.Validate();
    core::LocalizerCore global(g);
    global.SetMap(bundle);
    const double t_call = bench::Now();
    global.SetGlobal();
    int done = 0;
    for (int tick = 0; tick < 20 * so.step_rate && done < 2; ++tick) {
      sim.Step();
      if (!sim.scan_due()) continue;
      const core::UpdateResult r =
          global.ProcessScan({sim.scan_view(), mount, false, sim.odom_pose(), 100.0 + sim.time()});
      if (!Updated(r)) continue;
      (++done == 1 ? global_start_s : global_correction_s) = bench::Now() - t_call;
      if (done == 2) {
        const core::Pose2& e = global.estimate().mean;
        global_error_m = std::hypot(e.x - sim.truth().x, e.y - sim.truth().y);
      }
    }
  }
  const double rss_peak = StatusMiB("VmHWM");

  std::string tiles;
  if (tiled) {
    const core::TiledLutRaycaster::Stats s = tiled->stats();
    tiles = " tiles built " + std::to_string(s.built) + ", evicted " + std::to_string(s.evicted) +
            ", poses from the source " + std::to_string(s.source_poses) + "; " +
            std::to_string(ms_tiled.size()) + " updates from tiles only: p50 " +
            std::to_string(bench::Quantile(ms_tiled, 0.5)) + " ms;";
  }
  const double p50 = bench::Quantile(ms, 0.5), p99 = bench::Quantile(ms, 0.99);
  std::string interim_text;
  if (!interim.empty()) {
    interim_text = " interim " + interim + " built in " + std::to_string(interim_build_s) +
                   " s served " + std::to_string(ms_interim.size()) + " updates (p50 " +
                   std::to_string(bench::Quantile(ms_interim, 0.5)) + " ms), swapped for " +
                   bundle->method + " " + std::to_string(swap_s) + " s after the start;";
  }
  std::printf(
      "map %s: %d x %d cells (%.1f M); raycaster %s (%s) holding %.1f MiB;%s%s\n"
      "start-up %.2f s (load %.2f s, raycaster and model %.2f s, first update %.1f ms); "
      "%lld updates of %d particles x %d beams on %d thread(s): p50 %.3f ms, p99 %.3f ms, "
      "worst error after 2 s %.2f m (%lld collisions); peak RSS %.0f MiB (tracking %.0f MiB); "
      "global with %d "
      "particles: cloud drawn %.2f s, first correction %.2f s after the call, then %.2f m off\n",
      map_name.c_str(), grid->width(), grid->height(), grid->cell_count() / 1e6,
      bundle->caster->name(), bundle->note.empty() ? "asked for" : bundle->note.c_str(),
      bundle->caster->memory_bytes() / (1024.0 * 1024.0), tiles.c_str(), interim_text.c_str(),
      startup_s, t_loaded - t_start, t_built - t_loaded, first_update_s * 1e3,
      static_cast<long long>(updates), particles, o.scan.max_beams, o.filter.threads, p50, p99,
      worst_error, static_cast<long long>(sim.collisions()), rss_peak, rss_tracking,
      global_particles, global_start_s, global_correction_s, global_error_m);
  bench::JsonLine j;
  j.Add("tool", "map_scale_bench").Add("map", map_name).Add("cpu", bench::CpuName());
  j.Add("cells", grid->cell_count()).Add("raycaster", bundle->caster->name());
  j.Add("raycaster_note", bundle->note);
  j.Add("raycaster_mib", bundle->caster->memory_bytes() / (1024.0 * 1024.0));
  j.Add("particles", particles).Add("beams", o.scan.max_beams).Add("threads", o.filter.threads);
  j.Add("load_s", t_loaded - t_start).Add("build_s", t_built - t_loaded);
  j.Add("first_update_ms", first_update_s * 1e3).Add("startup_s", startup_s);
  j.Add("updates", updates).Add("update_ms_p50", p50).Add("update_ms_p99", p99);
  j.Add("interim_raycaster", interim).Add("interim_build_s", interim_build_s);
  j.Add("updates_on_interim", static_cast<int64_t>(ms_interim.size()));
  j.Add("update_ms_p50_interim",
        ms_interim.empty() ? std::nan("") : bench::Quantile(ms_interim, 0.5));
  j.Add("swap_s", swap_s);
  if (tiled) {
    j.Add("tiles_built", tiled->stats().built).Add("tiles_evicted", tiled->stats().evicted);
    j.Add("source_poses", tiled->stats().source_poses);
    j.Add("updates_from_tiles_only", static_cast<int64_t>(ms_tiled.size()));
    j.Add("update_ms_p50_tiles_only", bench::Quantile(ms_tiled, 0.5));
  }
  j.Add("worst_error_m", worst_error).Add("collisions", sim.collisions());
  j.Add("rss_peak_mib", rss_peak).Add("rss_tracking_mib", rss_tracking);
  j.Add("global_particles", global_particles).Add("global_threads", cli.Get<int>("global-threads"));
  j.Add("global_start_s", global_start_s);
  j.Add("global_first_correction_s", global_correction_s);
  j.Add("global_error_m", global_error_m);
  std::printf("%s\n", j.str().c_str());
  return 0;
}

}  // namespace
}  // namespace racecar_mcl

int main(int argc, char** argv) {
  namespace tools = racecar_mcl::tools;
  tools::CommandLine cli(
      "map_scale_bench",
      "what a map's size costs the localizer: memory, start-up, update time while tracking\n"
      "and the start of a global localization (the localizer's core and the simulator, no ROS\n"
      "master); prints a summary and one JSON line.",
      "[--map FILE.yaml] [--route FILE.yaml] [--params FILE.yaml] [--particles N] [--beams N] "
      "[--threads N]\n"
      "       [--seconds S] [--global-particles N] [--global-threads N] [--set YAML]",
      "Tracking: the simulator drives --seconds of sim time along <map>.route.yaml (gaussian\n"
      "odometry noise, seed 1), the filter starts 0.14 m off the truth with --particles fixed.\n"
      "start-up = map load + raycaster and sensor model build + the first update; when the\n"
      "raycaster is slow to build (lut on more than 1 M cells) an interim_raycaster serves\n"
      "first, as in the node, and the update figures are those on the full raycaster\n"
      "(interim_raycaster none: wait for it).\n"
      "Global: a second core on the same map bundle, adaptive up to --global-particles; the\n"
      "times from the call (SetGlobal) to the end of the first update (the cloud drawn) and\n"
      "of the second (the first correction), and how far the estimate is from the truth then.\n"
      "RSS is the process's peak (VmHWM).");
  cli.flags()("map", tools::Text("maps/basement.yaml", "FILE"),
              "the map_server yaml; its route is <map>.route.yaml")(
      "params", tools::Text("", "FILE"),
      "a rosparam yaml like cfg/sim.yaml (empty: the node's defaults)")(
      "route", tools::Text("", "FILE"), "the route (empty: <map>.route.yaml)")(
      "particles", tools::Int(4000), "particles while tracking (fixed count)")(
      "beams", tools::Int(61), "beams per scan")("threads", tools::Int(1), "the filter's threads")(
      "seconds", tools::Number(30.0), "[s] of sim time tracking")(
      "global-particles", tools::Int(100000), "max_particles of the global start (0: none)")(
      "global-threads", tools::Int(1), "the filter's threads for the global start (0: all)")(
      "set", tools::Text("", "YAML"), "parameter overrides, a yaml mapping");
  return tools::Main(&cli, racecar_mcl::Bench, argc, argv);
}
