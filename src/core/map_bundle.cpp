#include "racecar_mcl/core/map_bundle.h"

#include <algorithm>
#include <sstream>
#include <stdexcept>

#include "racecar_mcl/core/lut.h"
#include "racecar_mcl/core/tiled_lut.h"

namespace racecar_mcl::core {

namespace {

RaycasterOptions CasterOptions(const MapBundleOptions& o, double max_range) {
  RaycasterOptions r = o.caster;
  r.max_range = max_range;
  return r;
}

}  // namespace

const ParamTable<MapBundleOptions>& MapBundleParams() {
  using O = MapBundleOptions;
  static const ParamTable<O> table = [] {
    ParamTable<O> t(
        "Raycasting",
        {param::Text("raycaster", &O::raycaster, RaycasterMethods(),
                     "the raycasting method (lut falls back to "
                     "tiled_lut above lut_max_memory_mb)"),
         param::Text("interim_raycaster", &O::interim_raycaster, {"cddt", "ray_marching", "none"},
                     "serves while a raycaster slow to build (lut, pcddt) is "
                     "built on the map, swapped for it between two updates "
                     "when ready; none: no scan is served until it is")});
    return t.Include(&O::caster, RaycasterParams());
  }();
  return table;
}

void MapBundleOptions::Validate() const {
  CheckOptions(MapBundleParams(), *this);
  CasterOptions(*this, 10.0).Validate();  // the range is checked with the scan options
}

bool operator==(const SensorModelOptions& a, const SensorModelOptions& b) {
  // Every parameter of the table, so that a new one cannot be forgotten here.
  for (const ParamEntry<SensorModelOptions>& e : SensorModelParams().entries()) {
    if (e.get(a) != e.get(b)) return false;
  }
  return true;
}

bool SameRaycaster(const MapBundleOptions& a, double range_a, const MapBundleOptions& b,
                   double range_b) {
  const RaycasterOptions ra = CasterOptions(a, range_a), rb = CasterOptions(b, range_b);
  return a.raycaster == b.raycaster && ra.max_range == rb.max_range && ra.unknown == rb.unknown &&
         ra.theta_bins == rb.theta_bins && ra.lut_max_memory_mb == rb.lut_max_memory_mb &&
         ra.lut_tile_cache_mb == rb.lut_tile_cache_mb;
}

std::string RaycasterFor(const MapBundleOptions& options, const SensorModelOptions& sensor) {
  const SensorModelRegistration* model = FindSensorModel(sensor.model);
  if (model && !model->raycasts && options.raycaster == "lut") return "ray_marching";
  return options.raycaster;
}

bool RaycasterServes(const MapBundle& bundle, const MapBundleOptions& options,
                     const SensorModelOptions& sensor, double max_range) {
  MapBundleOptions want = options;
  const SensorModelRegistration* model = FindSensorModel(sensor.model);
  want.raycaster =
      model && !model->raycasts ? bundle.options.raycaster : RaycasterFor(options, sensor);
  return SameRaycaster(bundle.options, bundle.caster->options().max_range, want, max_range);
}

std::string ChooseRaycaster(const OccupancyGrid& grid, const MapBundleOptions& options,
                            const SensorModelOptions& sensor, double max_range, std::string* note) {
  const RaycasterOptions ro = CasterOptions(options, max_range);
  const std::string method = RaycasterFor(options, sensor);
  std::ostringstream why;
  if (method != options.raycaster) {
    why << "sensor model " << sensor.model << " does not raycast: " << method << " instead of "
        << options.raycaster << " (for the scan agreement and the fake scan)";
  }
  std::string chosen = method;
  if (method == "lut") {
    const double mb = LutRaycaster::TableBytes(grid, ro) / (1024.0 * 1024.0);
    if (mb > ro.lut_max_memory_mb) {
      why << "lut would need " << mb << " MiB > lut_max_memory_mb " << ro.lut_max_memory_mb
          << ": using tiled_lut (" << TiledLutRaycaster::FixedBytes(grid, ro) / (1024.0 * 1024.0)
          << " MiB + tiles up to lut_tile_cache_mb " << ro.lut_tile_cache_mb << " MiB)";
      chosen = "tiled_lut";
    }
  }
  if (note) *note = why.str();
  return chosen;
}

std::shared_ptr<const MapBundle> BuildMapBundle(std::shared_ptr<const OccupancyGrid> grid,
                                                const MapBundleOptions& options,
                                                const SensorModelOptions& sensor, double max_range,
                                                ThreadPool* pool) {
  options.Validate();
  sensor.Validate();
  if (!grid) throw std::invalid_argument("map bundle: no map");
  auto bundle = std::make_shared<MapBundle>();
  bundle->grid = grid;
  bundle->options = options;
  bundle->options.raycaster = RaycasterFor(options, sensor);
  bundle->sensor_options = sensor;
  bundle->max_range = max_range;
  const RaycasterOptions ro = CasterOptions(options, max_range);
  bundle->method = ChooseRaycaster(*grid, options, sensor, max_range, &bundle->note);
  bundle->caster = MakeRaycaster(bundle->method, grid, ro, pool);
  SensorModelContext context;
  context.options = sensor;
  context.max_range = max_range;
  context.grid = grid;
  context.caster = bundle->caster;
  context.pool = pool;
  bundle->sensor = MakeSensorModel(context);
  return bundle;
}

std::shared_ptr<const MapBundle> WithSensorModel(const std::shared_ptr<const MapBundle>& bundle,
                                                 const SensorModelOptions& sensor, double max_range,
                                                 ThreadPool* pool) {
  if (bundle->sensor_options == sensor && bundle->max_range == max_range) return bundle;
  auto next = std::make_shared<MapBundle>(*bundle);
  SensorModelContext context;
  context.options = sensor;
  context.max_range = max_range;
  context.grid = bundle->grid;
  context.caster = bundle->caster;
  context.previous = bundle->sensor.get();
  context.pool = pool;
  next->sensor = MakeSensorModel(context);
  next->sensor_options = sensor;
  next->max_range = max_range;
  return next;
}

}  // namespace racecar_mcl::core
