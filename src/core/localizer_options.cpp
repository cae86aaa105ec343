#include "racecar_mcl/core/localizer_options.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace racecar_mcl::core {

namespace {

const ParamTable<LocalizerOptions>& OwnParams() {
  using O = LocalizerOptions;
  static const ParamTable<O> table(
      "Input limits",
      {param::Number("max_odom_jump", &O::max_odom_jump, Above(0.0), "m",
                     "a longer odometry step is an odometry reset: not applied, counted"),
       param::Number("max_odom_jump_angle", &O::max_odom_jump_angle, Above(0.0), "rad",
                     "likewise for a turn"),
       param::Number("max_odom_speed", &O::max_odom_speed, AtLeast(0.0), "m/s",
                     "max_odom_jump grows by this times the step's duration (steps between "
                     "odometry readings when the scan brings them)"),
       param::Number("max_odom_turn_rate", &O::max_odom_turn_rate, AtLeast(0.0), "rad/s",
                     "max_odom_jump_angle grows by this times the step's duration"),
       param::Number("max_initial_pose_distance", &O::max_initial_pose_distance, AtLeast(0.0), "m",
                     "initial poses farther than this from the map are refused")});
  return table;
}

}  // namespace

const ParamTable<LocalizerOptions>& LocalizerParams() {
  using O = LocalizerOptions;
  static const ParamTable<O> table = [] {
    ParamTable<O> t;
    t.Include(&O::filter, ParticleFilterParams());
    t.Include(&O::motion, MotionModelParams());
    t.Include(&O::sensor, SensorModelParams());
    t.Include(&O::scan, ScanParams());
    t.Include(&O::map, MapBundleParams());
    t.Include(&O::policy, UpdatePolicyParams());
    t.Include(&O::recovery, RecoveryParams());
    for (const ParamEntry<O>& e : OwnParams().entries()) t.Add(e);
    return t;
  }();
  return table;
}

void LocalizerOptions::Validate() const {
  recovery.Validate();
  filter.Validate();
  motion.Validate();
  sensor.Validate();
  scan.Validate();
  map.Validate();
  policy.Validate();
  CheckOptions(OwnParams(), *this);
}

void ApplyAmclConventions(const ParamSource& source, const std::vector<std::string>& aliases_used,
                          LocalizerOptions* options, std::vector<std::string>* notes) {
  SensorModelOptions& s = options->sensor;
  auto read_as = [&](const std::string& prefix) {
    return std::any_of(aliases_used.begin(), aliases_used.end(),
                       [&](const std::string& a) { return a.rfind(prefix, 0) == 0; });
  };
  const bool amcl_weights = read_as("laser_z_");
  const double sum = s.z_hit + s.z_short + s.z_max + s.z_rand;
  if (amcl_weights && sum > 0.0 && std::abs(sum - 1.0) > 1e-6) {
    s.z_hit /= sum;
    s.z_short /= sum;
    s.z_max /= sum;
    s.z_rand /= sum;
    std::ostringstream note;
    note << "amcl's laser_z_hit, laser_z_short, laser_z_max, laser_z_rand sum to " << sum
         << ": scaled to sum 1 (z_hit " << s.z_hit << ", z_short " << s.z_short << ", z_max "
         << s.z_max << ", z_rand " << s.z_rand << ")";
    notes->push_back(note.str());
  }
  // amcl's beam model has only the exponential short part.
  if (read_as("laser_") && !source.Has("short_model") &&
      s.short_model != SensorModelOptions::ShortModel::kExponential) {
    s.short_model = SensorModelOptions::ShortModel::kExponential;
    notes->push_back("short_model exponential, amcl's (lambda_short is its rate)");
  }
  // Only for an amcl file (read under amcl's names): our own files keep the rule that a count
  // outside [min_particles, max_particles] is refused.
  ParticleFilterOptions& f = options->filter;
  if (!aliases_used.empty() && !source.Has("particles") && f.max_particles > 0 &&
      (f.particles < f.min_count() || f.particles > f.max_particles)) {
    const int before = f.particles;
    f.particles =
        std::clamp(f.particles, std::min(f.min_count(), f.max_particles), f.max_particles);
    notes->push_back("particles (not given) " + std::to_string(before) + " is outside [" +
                     std::to_string(f.min_count()) + ", " + std::to_string(f.max_particles) +
                     "]: " + std::to_string(f.particles) + " particles for a Gaussian start");
  }
}

void LoadLocalizerOptions(const ParamSource& params, LocalizerOptions* options) {
  LocalizerOptions o = *options;
  std::vector<std::string> aliases, notes;
  LocalizerParams().Load(params, &o, &aliases);
  ApplyAmclConventions(params, aliases, &o, &notes);
  o.Validate();
  *options = o;
}

void LoadLocalizerOptions(const std::string& file, const std::string& command_line,
                          const std::string& overrides, LocalizerOptions* options) {
  LoadLocalizerOptions(file, "", command_line, overrides, options);
}

void LoadLocalizerOptions(const std::string& file, const std::string& file_overrides,
                          const std::string& command_line, const std::string& overrides,
                          LocalizerOptions* options) {
  const YamlParams base =
      file.empty() ? YamlParams::FromText("", "the defaults") : YamlParams(file);
  const YamlParams second = file_overrides.empty() ? YamlParams::FromText("", "no overrides file")
                                                   : YamlParams(file_overrides);
  const YamlParams command = YamlParams::FromText(command_line, "the command line");
  const YamlParams set = YamlParams::FromText(overrides, "--set");
  LoadLocalizerOptions(LayeredParams(set, LayeredParams(command, LayeredParams(second, base))),
                       options);
}

std::shared_ptr<const MapBundle> BuildMapBundle(std::shared_ptr<const OccupancyGrid> grid,
                                                const LocalizerOptions& options, ThreadPool* pool) {
  options.Validate();
  return BuildMapBundle(std::move(grid), options.map, options.sensor, options.scan.max_range, pool);
}

}  // namespace racecar_mcl::core
