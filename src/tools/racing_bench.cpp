// racing_bench: the localizer at racing speed without ROS (`racing_bench --help`): the simulated
// car races a track at its speed profile with a sweeping lidar under a slip condition, and two
// localizers, deskew on and off, are fed the same scans and odometry. Per run: RMSE, cross-track
// p95, max and mean |heading error|. Prints a table and JSON lines.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include "bench_util.h"
#include "command_line.h"
#include "racecar_mcl/core/localizer_core.h"
#include "racecar_mcl/core/localizer_options.h"
#include "racecar_mcl/core/map_loader.h"
#include "racecar_mcl/core/pose_buffer.h"
#include "racecar_mcl/sim/metrics.h"
#include "racecar_mcl/sim/pose_error.h"
#include "racecar_mcl/sim/simulation.h"

namespace racecar_mcl {
namespace {

// [s] The odometry kept around a scan for deskewing: ScanPath's margin (src/ros/scan_input.h).
constexpr double kSweepMargin = 0.05;
// [m] An estimate farther than this from the truth counts as lost.
constexpr double kLostDistance = 1.0;

struct Errors {
  std::vector<double> xy, cross, yaw;
  std::vector<sim::EvaluationRow> rows;  // kept only with --trace
  int scans = 0, deskewed = 0;
  double update_ms = 0.0;
};

struct Localizer {
  std::unique_ptr<core::LocalizerCore> core;
  Errors errors;
};

struct Setup {
  std::shared_ptr<const core::OccupancyGrid> grid;
  std::vector<sim::Waypoint> route;
  core::LocalizerOptions options;
  std::shared_ptr<const core::MapBundle> bundle;
  sim::OdometryCondition odometry = sim::OdometryCondition::kGaussian;
  double seconds = 20.0;
  bool trace = false;
};

/// One simulated race; the localizers (deskew on, off) see the same scans and odometry: the
/// odometry at a scan's stamp interpolated from the 50 Hz messages received so far, the ones
/// since the last scan as its path, and those around its sweep for deskewing (the nodelet's and
/// mcl_replay's inputs, src/ros/scan_input.cpp).
void Race(const Setup& setup, double speed, sim::SlipCondition slip, uint64_t seed,
          std::vector<Localizer>* localizers) {
  sim::SimulationOptions so = sim::RacingOptions(speed, slip);
  so.odometry.condition = setup.odometry;
  so.seed = seed;
  sim::Simulation sim(setup.grid, setup.route, so);
  core::PoseBuffer::Options bo = core::OdometryBufferOptions();
  core::PoseBuffer odom(bo);
  odom.Insert(0.0, sim.odom_pose());
  const core::SensorOffset mount{static_cast<float>(so.laser_mount.x),
                                 static_cast<float>(so.laser_mount.y),
                                 static_cast<float>(so.laser_mount.theta)};
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  cov.diagonal() << 0.01, 0.01, 0.003;
  for (Localizer& l : *localizers) {
    std::string why;
    l.core->SetInitialPose(sim.truth(), cov, &why);
  }
  std::vector<core::TimedPose> path, sweep;
  while (sim.time() < setup.seconds) {
    sim.Step();
    if (sim.odom_due()) odom.Insert(sim.time(), sim.odom_pose());
    if (!sim.scan_due()) continue;
    const double stamp = sim.scan_stamp();
    core::Pose2 at_stamp;
    if (odom.At(stamp, &at_stamp) != core::PoseBuffer::Lookup::kOk) continue;
    const double sweep_s = sim.scan_time_increment() * (so.lidar.beams - 1);
    sweep.clear();
    odom.Between(stamp - kSweepMargin, stamp + sweep_s + kSweepMargin, &sweep);
    const core::Pose2 truth = sim.scan_poses().front();  // base_link at the stamp
    for (Localizer& l : *localizers) {
      core::LocalizerCore& c = *l.core;
      path.clear();
      if (c.has_odometry_anchor()) odom.Between(c.last_stamp(), stamp, &path);
      core::ScanInput in{sim.scan_view(), mount, false, at_stamp, stamp};
      in.odom_path = path.data();
      in.odom_path_size = path.size();
      in.sweep_odom = sweep.data();
      in.sweep_odom_size = sweep.size();
      const double t0 = bench::Now();
      const core::UpdateResult r = c.ProcessScan(in);
      l.errors.update_ms += (bench::Now() - t0) * 1e3;
      if (r.status != core::UpdateResult::Status::kUpdated &&
          r.status != core::UpdateResult::Status::kStationary) {
        continue;
      }
      const sim::PoseError e = sim::ComputePoseError(truth, c.estimate().mean);
      l.errors.xy.push_back(e.distance);
      l.errors.cross.push_back(std::abs(e.cross_track));
      l.errors.yaw.push_back(std::abs(e.theta));
      ++l.errors.scans;
      l.errors.deskewed += r.deskewed;
      if (setup.trace) {
        sim::EvaluationRow row;
        row.t = stamp;
        row.stamp = stamp;
        row.truth = truth;
        row.estimate = c.estimate().mean;
        row.odom = at_stamp;
        row.ess = r.ess;
        row.particles = static_cast<double>(c.filter().size());
        row.update_ms = (bench::Now() - t0) * 1e3;
        row.agreement = std::nan("");
        l.errors.rows.push_back(row);
      }
    }
  }
}

/// A number of a list flag; UsageError naming the flag for anything else.
double ParseNumber(const std::string& flag, const std::string& text) {
  size_t used = 0;
  double v = std::nan("");
  try {
    v = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != text.size() || !std::isfinite(v)) {
    throw tools::UsageError("--" + flag + ": '" + text + "' is not a number");
  }
  return v;
}

/// "maps/raceway.yaml" -> "raceway".
std::string MapStem(const std::string& path) {
  std::string stem = path.substr(path.find_last_of('/') + 1);
  return stem.substr(0, stem.find('.'));
}

double Rmse(const std::vector<double>& v) {
  double s = 0.0;
  for (double x : v) s += x * x;
  return v.empty() ? std::nan("") : std::sqrt(s / v.size());
}

double Mean(const std::vector<double>& v) {
  double s = 0.0;
  for (double x : v) s += x;
  return v.empty() ? std::nan("") : s / v.size();
}

double Max(const std::vector<double>& v) {
  return v.empty() ? std::nan("") : *std::max_element(v.begin(), v.end());
}

int Bench(const tools::CommandLine& cli) {
  // The command line first: a bad value is a usage error whatever the files hold.
  std::vector<double> speeds;
  for (const std::string& s : bench::Split(cli.Get<std::string>("speeds"))) {
    speeds.push_back(ParseNumber("speeds", s));
    if (!(speeds.back() > 0.0 && speeds.back() <= 10.0)) {
      throw tools::UsageError("--speeds: each in (0, 10] m/s, got " + s);
    }
  }
  std::vector<sim::SlipCondition> slips;
  for (const std::string& s : bench::Split(cli.Get<std::string>("slip"))) {
    try {
      slips.push_back(sim::ParseSlipCondition(s));
    } catch (const std::invalid_argument& e) {
      throw tools::UsageError(std::string("--slip: ") + e.what());
    }
  }
  std::vector<int> seeds;
  for (const std::string& s : bench::Split(cli.Get<std::string>("seeds"))) {
    const double v = ParseNumber("seeds", s);
    if (v < 0 || v != std::floor(v) || v > 1e9) {
      throw tools::UsageError("--seeds: each an integer >= 0, got " + s);
    }
    seeds.push_back(static_cast<int>(v));
  }
  sim::OdometryCondition odometry;
  try {
    odometry = sim::ParseOdometryCondition(cli.Get<std::string>("odometry-noise"));
  } catch (const std::invalid_argument& e) {
    throw tools::UsageError(std::string("--odometry-noise: ") + e.what());
  }
  if (!(cli.Get<double>("seconds") > 0.0)) throw tools::UsageError("--seconds must be > 0");
  if (cli.Given("trace") && !std::filesystem::is_directory(cli.Get<std::string>("trace"))) {
    throw tools::UsageError("--trace: '" + cli.Get<std::string>("trace") + "' is not a directory");
  }
  const std::string map = cli.Get<std::string>("map");
  Setup setup;
  core::LoadLocalizerOptions(cli.Get<std::string>("params"),
                             cli.Given("overrides") ? cli.Get<std::string>("overrides") : "",
                             "particles: " + std::to_string(cli.Get<int>("particles")),
                             cli.Get<std::string>("set"), &setup.options);
  setup.grid = std::make_shared<const core::OccupancyGrid>(core::LoadMap(map));
  setup.route = sim::LoadRoute(sim::RouteFileFor(map));
  setup.bundle = core::BuildMapBundle(setup.grid, setup.options);
  setup.odometry = odometry;
  setup.seconds = cli.Get<double>("seconds");
  setup.trace = cli.Given("trace");
  std::ofstream out;
  if (cli.Given("out")) {
    out.open(cli.Get<std::string>("out"));
    if (!out) throw std::runtime_error("cannot write " + cli.Get<std::string>("out"));
  }
  const char* modes[] = {"on", "off"};
  std::printf("%6s %-9s %4s %-6s %9s %9s %8s %9s %7s %6s %8s\n", "speed", "slip", "seed", "deskew",
              "rmse_m", "xtrk_p95", "max_m", "yaw_deg", "lost", "scans", "ms/scan");
  for (const double speed : speeds) {
    for (const sim::SlipCondition slip : slips) {
      for (const int seed : seeds) {
        std::vector<Localizer> localizers(2);
        for (int k = 0; k < 2; ++k) {
          core::LocalizerOptions o = setup.options;
          o.scan.deskew = k == 0 ? core::DeskewMode::kOn : core::DeskewMode::kOff;
          localizers[k].core = std::make_unique<core::LocalizerCore>(o);
          localizers[k].core->SetMap(setup.bundle);
        }
        Race(setup, speed, slip, static_cast<uint64_t>(seed), &localizers);
        for (int k = 0; k < 2; ++k) {
          const Errors& e = localizers[k].errors;
          const double rmse = Rmse(e.xy), p95 = sim::Percentile(e.cross, 95.0);
          const double max = Max(e.xy), yaw = Mean(e.yaw) * 180.0 / core::kPi;
          const long lost =
              std::count_if(e.xy.begin(), e.xy.end(), [](double d) { return d > kLostDistance; });
          const double ms = e.scans > 0 ? e.update_ms / e.scans : std::nan("");
          std::printf("%6.1f %-9s %4d %-6s %9.4f %9.4f %8.3f %9.3f %7ld %6d %8.2f\n", speed,
                      sim::ToString(slip), seed, modes[k], rmse, p95, max, yaw, lost, e.scans, ms);
          std::fflush(stdout);
          bench::JsonLine j;
          j.Add("tool", "racing_bench").Add("map", map).Add("speed_cap", speed);
          j.Add("slip", sim::ToString(slip)).Add("seed", seed).Add("deskew", modes[k]);
          j.Add("odometry_noise", sim::ToString(setup.odometry));
          j.Add("particles", setup.options.filter.particles).Add("seconds", setup.seconds);
          j.Add("rmse_m", rmse).Add("cross_track_p95_m", p95).Add("max_m", max);
          j.Add("mean_abs_yaw_deg", yaw).Add("scans_beyond_1m", int64_t{lost});
          j.Add("scans", e.scans).Add("deskewed", e.deskewed).Add("update_ms_mean", ms);
          j.Add("cpu", bench::CpuName());
          if (out) out << j.str() << std::endl;  // each run as soon as it is done
          if (setup.trace) {
            char name[128];
            std::snprintf(name, sizeof(name), "/%s_%g_%s_%d_deskew_%s.csv", MapStem(map).c_str(),
                          speed, sim::ToString(slip), seed, modes[k]);
            const std::string path = cli.Get<std::string>("trace") + name;
            std::ofstream csv(path);
            if (!csv) throw std::runtime_error("cannot write " + path);
            csv << sim::EvaluationCsvHeader();
            for (const sim::EvaluationRow& row : e.rows) csv << sim::FormatEvaluationRow(row);
          }
          std::printf("%s\n", j.str().c_str());
        }
      }
    }
  }
  return 0;
}

}  // namespace
}  // namespace racecar_mcl

int main(int argc, char** argv) {
  using namespace racecar_mcl;
  tools::CommandLine cli(
      "racing_bench",
      "the localizer at racing speed without ROS: the simulated car races a track at its\n"
      "speed profile with a sweeping lidar and wheel slip; deskew on and off see the same data.",
      "[--map M.yaml] [--params FILE] [--speeds 2,5,8] [--slip none,moderate,heavy] "
      "[--seeds 1] [--seconds S] [--out FILE]",
      "Per run (speed cap, slip condition, seed) and deskew mode: rmse_m (position, over every\n"
      "scan after the initial pose at the truth), xtrk_p95 (95th percentile of |cross-track\n"
      "error|), max_m, yaw_deg (mean |heading error|), lost (scans farther than 1 m), ms/scan\n"
      "(mean ProcessScan wall time). The truth is base_link at each scan's stamp (its first\n"
      "beam). sim::RacingOptions (docs/simulator.md); make bench-racing runs both tracks with\n"
      "--overrides cfg/race.yaml --seeds 1,2,3 --seconds 30 (docs/benchmarks.md).");
  cli.flags()("map", tools::Text("maps/raceway.yaml", "FILE"), "track map yaml with a route")(
      "params", tools::Text("cfg/sim.yaml", "FILE"), "localizer parameter yaml")(
      "overrides", tools::Optional("FILE"),
      "a second parameter yaml over --params (sim.launch's localizer_overrides), e.g. "
      "cfg/race.yaml")("set", tools::Text("", "YAML"),
                       "parameter overrides, e.g. \"{motion_model: slip}\"")(
      "particles", tools::Int(4000), "particles")("speeds", tools::Text("2,5,8", "LIST"),
                                                  "[m/s] speed caps of the profile")(
      "slip", tools::Text("none,moderate,heavy", "LIST"), "slip conditions")(
      "seeds", tools::Text("1", "LIST"), "simulator seeds")("seconds", tools::Number(15.0),
                                                            "[s] of sim time per run")(
      "odometry-noise", tools::Text("gaussian", "NAME"), "none | gaussian | drift, besides slip")(
      "out", tools::Optional("FILE"), "also write the JSON lines there")(
      "trace", tools::Optional("DIR"),
      "also write each run's per-scan CSV there (mcl_replay's columns; scripts/mcl_report.py)");
  return tools::Main(&cli, Bench, argc, argv);
}
