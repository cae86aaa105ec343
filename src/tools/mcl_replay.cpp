// mcl_replay: the localizer's core over a recorded bag, as fast as possible, no ROS master
// (`mcl_replay --help`: the flags, what is written, when a replay is refused). Exit codes: 0,
// 1 (bad input), 2 (bad command line), 3 (refused: too few scans processed, no figures).
#include <sys/stat.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <limits>
#include <string>

#include "bench_util.h"
#include "command_line.h"
#include "racecar_mcl/ros/bag_replay.h"
#include "racecar_mcl/ros/params.h"
#include "racecar_mcl/ros/scan_input.h"
#include "racecar_mcl/sim/metrics.h"
#include "racecar_mcl/sim/pose_error.h"

namespace racecar_mcl {
namespace {

constexpr int kExitRefused = 3;  // too few scans processed: no accuracy figure

core::Pose2 ParsePose(const tools::CommandLine& cli, const char* flag) {
  const std::vector<double> v = tools::NumberList(flag, cli.Get<std::string>(flag), 3);
  return core::Pose2{v[0], v[1], v[2]};
}

void WriteTum(const std::string& path, const std::vector<std::pair<double, core::Pose2>>& poses) {
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (!f) throw std::runtime_error("cannot write " + path);
  for (const auto& [t, p] : poses) {
    const core::YawQuaternion q = core::QuaternionFromYaw(p.theta);
    std::fprintf(f, "%.6f %.6f %.6f 0 %.9f %.9f %.9f %.9f\n", t, p.x, p.y, q.x, q.y, q.z, q.w);
  }
  std::fclose(f);
}

void Progress(long done, long total) {
  const int width = 30;
  const int filled = total > 0 ? static_cast<int>(width * done / total) : width;
  std::fprintf(stderr, "\r  [%s%s] %3ld%% %ld/%ld scans", std::string(filled, '#').c_str(),
               std::string(width - filled, ' ').c_str(), total > 0 ? 100 * done / total : 100, done,
               total);
  if (done >= total) std::fprintf(stderr, "\n");
  std::fflush(stderr);
}

/// Why scans were dropped, for the JSON line.
void AddDropped(const ros_bridge::ReplayCounters& c, bench::JsonLine* json) {
  json->Add("stamps_out_of_order", int64_t{c.stamps_out_of_order})
      .Add("scans_rejected", int64_t{c.scans_rejected})
      .Add("no_odometry", int64_t{c.no_odometry})
      .Add("no_laser_transform", int64_t{c.no_laser_transform})
      .Add("before_reference", int64_t{c.before_reference})
      .Add("zero_stamps", int64_t{c.zero_stamps});
}

/// updates.csv: what the filter did at each estimate (status, odometry jump, ESS, the scan's
/// log-likelihood per beam and its short- and long-term averages, lost, injected particles,
/// whether the correction was retried with wider motion noise: 1 tried, 2 kept).
void WriteUpdates(const std::string& path, const std::vector<ros_bridge::ReplayRow>& rows) {
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (!f) throw std::runtime_error("cannot write " + path);
  std::fprintf(f,
               "stamp,status,odometry_jump,resampled,ess,log_likelihood,log_likelihood_fast,"
               "log_likelihood_slow,lost,injected,retried\n");
  for (const ros_bridge::ReplayRow& r : rows) {
    const core::UpdateResult& u = r.update;
    std::fprintf(f, "%.6f,%d,%d,%d,%.1f,%.4f,%.4f,%.4f,%d,%d,%d\n", r.stamp,
                 static_cast<int>(u.status), u.odometry_jump, u.resampled, u.ess, u.log_likelihood,
                 u.log_likelihood_fast, u.log_likelihood_slow, u.lost, u.injected, u.retried);
  }
  std::fclose(f);
}

/// The refusal: the counts on stderr and in the JSON line and metrics.json ("refused": true),
/// no figure; estimates an earlier run left in `out` are removed so none is taken for this run's.
int Refuse(const ros_bridge::ReplayRefused& e, const ros_bridge::ReplayOptions& o,
           const std::string& out) {
  const ros_bridge::ReplayCounters& c = e.counters();
  std::fprintf(stderr, "mcl_replay: %s; no accuracy figures reported\n", e.what());
  bench::JsonLine json;
  json.Add("tool", "mcl_replay")
      .Add("bag", o.bag)
      .Add("refused", true)
      .Add("refused_before_map", e.before_map())
      .Add("min_processed", o.min_processed)
      .Add("scans", int64_t{c.scans})
      .Add("processed", int64_t{e.before_map() ? 0 : c.processed})
      .Add("processed_at_most", int64_t{c.processed});
  AddDropped(c, &json);
  for (const char* stale : {"estimates.csv", "updates.csv", "estimate.tum", "reference.tum"}) {
    std::remove((out + "/" + stale).c_str());
  }
  std::ofstream(out + "/metrics.json") << json.str() << "\n";
  std::printf("%s\n", json.str().c_str());
  return kExitRefused;
}

int Run(const tools::CommandLine& cli) {
  // Parameters: --set over the command line's map/odometry choices over the file.
  std::string cli_params = "map_file: \"" + cli.Get<std::string>("map") + "\"\nmap_source: file\n";
  if (cli.Given("odom-source")) {
    cli_params += "odom_source: " + cli.Get<std::string>("odom-source") + "\n";  // checked there
  }
  core::LocalizerOptions core;
  ros_bridge::RosSettings ros;
  ros_bridge::LoadToolParameters(cli.Get<std::string>("params"), cli_params,
                                 cli.Get<std::string>("set"), &core, &ros);

  ros_bridge::ReplayOptions o;
  o.bag = cli.Get<std::string>("bag");
  o.scan_topic = cli.Get<std::string>("scan-topic");
  o.odom_topic = cli.Get<std::string>("odom-topic");
  o.reference = cli.Get<std::string>("reference");
  o.global = cli.Switch("global");
  if (cli.Given("initial-pose")) o.initial_pose = ParsePose(cli, "initial-pose");
  if (cli.Given("laser-pose")) o.laser_pose = ParsePose(cli, "laser-pose");
  o.min_processed = cli.Get<double>("min-processed");
  o.odom_path = !cli.Switch("no-odom-path");
  o.interim = cli.Switch("interim");
  if (!(o.min_processed >= 0.0 && o.min_processed <= 1.0)) {
    throw tools::UsageError("--min-processed must be in [0, 1]");
  }
  const double kAgreeing = cli.Get<double>("agree-fraction");
  const double kAgreeHold = cli.Get<double>("agree-hold");
  const std::string out = cli.Get<std::string>("out");
  ::mkdir(out.c_str(), 0755);

  std::unique_ptr<ros_bridge::BagReplay> replay;
  try {
    replay = std::make_unique<ros_bridge::BagReplay>(core, ros, o);  // checks the bag first
    const bool bar = !cli.Switch("quiet") && ::isatty(STDERR_FILENO);
    replay->Run(bar ? Progress : std::function<void(long, long)>());
  } catch (const ros_bridge::ReplayRefused& e) {
    return Refuse(e, o, out);
  }

  // Outputs.
  const auto& rows = replay->rows();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  std::ofstream csv(out + "/estimates.csv");
  if (!csv) throw std::runtime_error("cannot write " + out + "/estimates.csv");
  csv << sim::EvaluationCsvHeader();
  std::vector<std::pair<double, core::Pose2>> est, ref;
  for (const ros_bridge::ReplayRow& r : rows) {
    sim::EvaluationRow e;
    e.t = r.stamp - rows.front().stamp;
    e.stamp = r.stamp;
    e.truth = r.has_reference ? r.reference : core::Pose2{nan, nan, nan};
    e.estimate = r.estimate;
    e.odom = r.odom;
    e.ess = r.ess;
    e.particles = r.particles;
    e.update_ms = r.update_ms;
    e.agreement = r.agreement;
    csv << sim::FormatEvaluationRow(e);
    est.emplace_back(r.stamp, r.estimate);
    if (r.has_reference) ref.emplace_back(r.stamp, r.reference);
  }
  WriteTum(out + "/estimate.tum", est);
  WriteUpdates(out + "/updates.csv", rows);
  const ros_bridge::ReplayCounters& c = replay->counters();
  const double rate = c.wall_s > 0.0 ? c.scans / c.wall_s : 0.0;
  bench::JsonLine json;
  json.Add("tool", "mcl_replay")
      .Add("bag", o.bag)
      .Add("particles", core.filter.particles)
      .Add("beams", core.scan.max_beams)
      .Add("raycaster", replay->core().map()->method)  // as built: tiled_lut after lut's fallback
      .Add("raycaster_note", replay->core().map()->note)
      .Add("interim_raycaster", replay->swap().interim)
      .Add("interim_scans", int64_t{replay->swap().scans_on_interim})
      .Add("raycaster_build_s", replay->swap().full_build_s)
      .Add("scans", int64_t{c.scans})
      .Add("processed", int64_t{c.processed})
      .Add("corrections", int64_t{c.corrections});
  AddDropped(c, &json);
  json.Add("odom_rejected", int64_t{c.odom_rejected})
      .Add("time_jumps", int64_t{c.time_jumps})
      .Add("odom_time_jumps", int64_t{c.odom_time_jumps})
      .Add("lost_events", static_cast<int64_t>(replay->core().counters().lost_events))
      .Add("injected_particles", static_cast<int64_t>(replay->core().counters().injected_particles))
      .Add("final_particles", static_cast<int64_t>(replay->core().filter().size()))
      .Add("wall_s", c.wall_s)
      .Add("scans_per_s", rate);
  std::printf("mcl_replay: raycaster %s%s%s\n", replay->core().map()->method.c_str(),
              replay->core().map()->note.empty() ? "" : ": ", replay->core().map()->note.c_str());
  if (!replay->swap().interim.empty()) {
    const ros_bridge::ReplaySwap& w = replay->swap();
    std::printf("mcl_replay: interim %s (built in %.2f s) served the first %ld scans; %s\n",
                w.interim.c_str(), w.interim_build_s, w.scans_on_interim,
                std::isfinite(w.full_build_s)
                    ? ("the full raycaster, built in " + std::to_string(w.full_build_s) +
                       " s beside the replay, the rest")
                          .c_str()
                    : "the replay ended before the full raycaster was built");
  }
  std::printf(
      "mcl_replay: %ld scans in %.2f s (%.0f scans/s): %ld estimates (%ld corrections); "
      "dropped: %s; %ld odometry messages refused\n",
      c.scans, c.wall_s, rate, c.processed, c.corrections, ros_bridge::DescribeDropped(c).c_str(),
      c.odom_rejected);
  if (c.time_jumps > 0 || c.odom_time_jumps > 0) {
    std::printf(
        "mcl_replay: time went back by more than %g s %ld times in the scans (the filter's time "
        "was reset) and %ld times in the odometry (the odometry read before was dropped)\n",
        ros_bridge::kTimeJumpBack, c.time_jumps, c.odom_time_jumps);
  }
  // Scan agreement (no reference needed): converged when at least --agree-fraction of the
  // beams agree with the map for --agree-hold s in a row. On a simulated run tracking gives
  // 0.97, a pose off by the small map's 180-degree symmetry 0.75.
  std::vector<double> times;
  std::vector<bool> agreeing;
  double agreement_sum = 0.0;
  long agreement_n = 0;
  for (const ros_bridge::ReplayRow& r : rows) {
    times.push_back(r.stamp - rows.front().stamp);
    agreeing.push_back(r.agreement >= kAgreeing);
    if (std::isfinite(r.agreement)) {
      agreement_sum += r.agreement;
      ++agreement_n;
    }
  }
  const double agreement_mean = agreement_n > 0 ? agreement_sum / agreement_n : nan;
  const double agreement_converge_s = sim::FirstHeldTime(times, agreeing, kAgreeHold);
  std::printf(
      "mcl_replay: scan agreement (beams within %.2f m of the map's prediction): mean "
      "%.3f; %s\n",
      o.agreement_tolerance, agreement_mean,
      std::isfinite(agreement_converge_s)
          ? ("at least " + std::to_string(kAgreeing) + " for " + std::to_string(kAgreeHold) +
             " s from t = " + std::to_string(agreement_converge_s) + " s")
                .c_str()
          : "never held at the --agree-fraction");
  json.Add("agreement_mean", agreement_mean).Add("agreement_converge_s", agreement_converge_s);
  std::string metrics = "{";
  if (!ref.empty()) {
    WriteTum(out + "/reference.tum", ref);
    const sim::Metrics m = sim::ComputeMetrics(replay->ErrorSamples(), sim::MetricsOptions());
    const std::string j = sim::ToJson(m);
    metrics = j.substr(0, j.size() - 1) + ", ";
    std::printf(
        "mcl_replay: against %s (%ld estimates without one): RMSE %.3f m, p95 %.3f m, "
        "max %.3f m, mean |yaw| %.2f deg, converged %s, update p50 %.2f ms, p99 %.2f "
        "ms\n",
        o.reference.c_str(), c.reference_missing, m.rmse_xy_m, m.p95_xy_m, m.max_xy_m,
        m.mean_abs_yaw_rad * 180.0 / core::kPi,
        m.converged ? (std::to_string(m.converge_s) + " s").c_str() : "never", m.update_ms_p50,
        m.update_ms_p99);
    json.Add("rmse_xy_m", m.rmse_xy_m)
        .Add("p95_xy_m", m.p95_xy_m)
        .Add("max_xy_m", m.max_xy_m)
        .Add("mean_abs_yaw_rad", m.mean_abs_yaw_rad)
        .Add("converge_s", m.converge_s);
  }
  char tail[160];
  std::snprintf(
      tail, sizeof(tail), "\"agreement_mean\": %s, \"agreement_converge_s\": %s}",
      std::isfinite(agreement_mean) ? std::to_string(agreement_mean).c_str() : "null",
      std::isfinite(agreement_converge_s) ? std::to_string(agreement_converge_s).c_str() : "null");
  std::ofstream(out + "/metrics.json") << metrics << tail << "\n";
  std::printf("mcl_replay: wrote %s/estimates.csv, estimate.tum, metrics.json%s\n", out.c_str(),
              ref.empty() ? "" : ", reference.tum");
  std::printf("%s\n", json.str().c_str());
  return 0;
}

}  // namespace
}  // namespace racecar_mcl

int main(int argc, char** argv) {
  namespace tools = racecar_mcl::tools;
  const racecar_mcl::ros_bridge::ReplayOptions defaults;
  tools::CommandLine cli(
      "mcl_replay",
      "the localizer's core over a recorded bag, as fast as the CPU allows, no ROS master,\n"
      "with the node's parameter files and loader; accuracy against a reference when given.",
      "--bag FILE.bag --map FILE.yaml [--params FILE.yaml] [--set YAML]\n"
      "       [--scan-topic T] [--odom-topic T] [--odom-source tf|topic]\n"
      "       [--initial-pose X,Y,THETA | --global] [--reference TOPIC|FILE.tum]\n"
      "       [--laser-pose X,Y,YAW] [--out DIR] [--agree-fraction F] [--agree-hold S]\n"
      "       [--min-processed F] [--no-odom-path] [--interim] [--quiet]",
      "The parameters are the node's (cfg/*.yaml, read with the node's loader); --set overrides\n"
      "them, --map sets map_file. Without --initial-pose / --global the first reference pose\n"
      "starts the filter (with the file's initial_cov_*).\n"
      "\n"
      "It reads the odometry, the tf tree and the reference first and checks the scans' headers\n"
      "against them, before it loads the map; then it feeds every scan in bag order with the\n"
      "odometry at its stamp and the laser mount from tf. A scan is processed when the filter\n"
      "ran on it (its motion update, with or without a sensor correction) and gave an estimate:\n"
      "one row of estimates.csv. The others are dropped and counted: stamps out of order (not\n"
      "after the last processed scan's), rejected (a bad scan), without odometry at the stamp,\n"
      "without a laser transform, before the reference began (when it is the start).\n"
      "\n"
      "Refused (exit 3): when fewer than --min-processed of the scans on the topic are processed\n"
      "(or none is), it prints the counts and no figure. When the check of the headers already\n"
      "shows it (no odometry, odometry not at the scans' stamps, stamps that do not increase:\n"
      "at most the longest increasing run of usable stamps can be processed), it refuses before\n"
      "loading the map. A refusal writes only DIR/metrics.json and the JSON line, with\n"
      "\"refused\": true and the counts, and removes estimates.csv, estimate.tum and\n"
      "reference.tum that an earlier run left in DIR.\n"
      "\n"
      "Writes to DIR: estimates.csv (the evaluator's columns plus the scan agreement, for\n"
      "scripts/mcl_report.py), updates.csv (per estimate: the update's status, odometry jump,\n"
      "ESS, log-likelihood per beam and its averages, lost, injected, retried), estimate.tum,\n"
      "metrics.json (with a reference the accuracy\n"
      "figures rmse_xy_m, p95_xy_m, max_xy_m, mean_abs_yaw_rad, converge_s, updates,\n"
      "update_ms_p50, update_ms_p99, with scripts/mcl_report.py's definitions; always the scan\n"
      "agreement: agreement_mean, agreement_converge_s = from when at least --agree-fraction of\n"
      "the beams agree with the map within 0.3 m for --agree-hold s) and with a reference\n"
      "reference.tum. Prints a summary and, last, one JSON line.\n"
      "Exit codes: 0 done, 1 bad input (bag, map, parameters), 2 bad command line, 3 refused.");
  cli.flags()("bag", tools::Required("FILE"), "the recording (required)")(
      "map", tools::Required("FILE"), "the map_server yaml (required)")(
      "params", tools::Text("", "FILE"),
      "a rosparam yaml like cfg/car.yaml (empty: the node's defaults)")(
      "set", tools::Text("", "YAML"),
      "parameter overrides, a yaml mapping: '{particles: 1000, threads: 1}'")(
      "scan-topic", tools::Text(defaults.scan_topic, "TOPIC"), "sensor_msgs/LaserScan")(
      "odom-topic", tools::Text(defaults.odom_topic, "TOPIC"),
      "nav_msgs/Odometry, with odom_source topic")(
      "odom-source", tools::Optional("tf|topic"),
      "odometry from tf odom -> base_link in /tf, or from --odom-topic (default: the "
      "parameter file's odom_source)")(
      "initial-pose", tools::Optional("X,Y,THETA"),
      "[m, m, rad] the start, base_link in the map (with the file's initial_cov_*)")(
      "global", tools::po::bool_switch(), "start with global localization")(
      "reference", tools::Text("", "TOPIC|FILE"),
      "the reference: a topic (PoseStamped, PoseWithCovarianceStamped or Odometry of base_link "
      "in the map) or a TUM file (empty: none, no accuracy figures)")(
      "laser-pose", tools::Optional("X,Y,YAW"),
      "[m, m, rad] the laser in base_link, when the bag's tf lacks it")(
      "out", tools::Text("results/replay", "DIR"), "output directory")(
      "agree-fraction", tools::Number(0.85),
      "[0, 1] beams that must agree for agreement_converge_s")("agree-hold", tools::Number(2.0),
                                                               "[s] how long they must agree")(
      "min-processed", tools::Number(defaults.min_processed),
      "[0, 1] refuse (exit 3, no figures) when fewer of the scans are processed")(
      "no-odom-path", tools::po::bool_switch(),
      "give the filter only the odometry at each scan, not the messages between two scans "
      "(odometry jumps are then judged on the whole step between scans)")(
      "interim", tools::po::bool_switch(),
      "serve with interim_raycaster while a raycaster slow to build (lut on a map of more than "
      "1 M cells) is built beside the replay, swapped in when ready, as the node starts; the "
      "run then depends on the machine's speed. Default: wait for the full build (reproducible)")(
      "quiet", tools::po::bool_switch(), "no progress bar");
  return tools::Main(&cli, racecar_mcl::Run, argc, argv);
}
