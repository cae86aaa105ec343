// Everything the localizer derives from a map: the grid, the raycaster chosen for it and the
// sensor model built on them. Built off the update thread (it may take seconds), swapped in
// whole between two updates.
#pragma once

#include <memory>
#include <string>

#include "racecar_mcl/core/occupancy_grid.h"
#include "racecar_mcl/core/raycaster.h"
#include "racecar_mcl/core/sensor_model.h"
#include "racecar_mcl/core/thread_pool.h"

namespace racecar_mcl::core {

/// The raycaster of a map bundle.
struct MapBundleOptions {
  /// A MakeRaycaster method: "lut" (default; falls back to "tiled_lut" when the table would
  /// exceed caster.lut_max_memory_mb), "tiled_lut", "pcddt", "cddt", "ray_marching" or
  /// "bresenham".
  std::string raycaster = "lut";
  /// A method quick to build that serves while the raycaster is built when that takes seconds
  /// (lut, pcddt; see InterimRaycaster, map_bundle_build.h): "cddt" (default), "ray_marching",
  /// or "none" (wait for the full build). Does not change the raycaster finally used.
  std::string interim_raycaster = "cddt";
  /// caster.max_range is not used: rays are cast to the localizer's range (ScanOptions).
  RaycasterOptions caster;
  /// Throws std::invalid_argument for an unknown method or bad raycaster options.
  void Validate() const;
};

/// The parameters of MapBundleOptions (docs/parameters.md).
const ParamTable<MapBundleOptions>& MapBundleParams();

struct MapBundle {
  std::shared_ptr<const OccupancyGrid> grid;
  std::shared_ptr<const Raycaster> caster;
  /// Built for `grid` and `caster` with `sensor_options` and `max_range`. Only the update
  /// thread (LocalizerCore) sets its observation and scores with it.
  std::shared_ptr<SensorModel> sensor;
  /// What `caster` was built for: the method asked for (RaycasterFor: ray_marching for lut
  /// under a model that does not raycast), before lut's fallback to tiled_lut.
  MapBundleOptions options;
  /// The method `caster` actually is (ChooseRaycaster: tiled_lut after lut's fallback); what
  /// logs and summaries name.
  std::string method;
  /// Built with an interim method (`method`) to serve until the bundle of `options` is built
  /// (BuildMapBundleStaged); `options` names what is coming, so reconfigurations judge by it.
  bool interim = false;
  SensorModelOptions sensor_options;
  double max_range = 0.0;  ///< [m] of the raycaster and the sensor model
  std::string note;        ///< e.g. why lut fell back to tiled_lut
};

/// The method a bundle of `grid` for `options`, `sensor` and `max_range` [m] is built with:
/// RaycasterFor, then lut's fallback to tiled_lut when its table would exceed
/// caster.lut_max_memory_mb. `note`, optional, gets why it differs from options.raycaster
/// (empty when it does not).
std::string ChooseRaycaster(const OccupancyGrid& grid, const MapBundleOptions& options,
                            const SensorModelOptions& sensor, double max_range,
                            std::string* note = nullptr);

/// Builds the raycaster and the sensor model for `grid` (may take seconds: call it away from
/// the update thread; `pool`, optional, parallelises the tables). `max_range` [m] is the
/// localizer's range. Throws std::invalid_argument for bad options or a grid the raycaster
/// refuses.
std::shared_ptr<const MapBundle> BuildMapBundle(std::shared_ptr<const OccupancyGrid> grid,
                                                const MapBundleOptions& options,
                                                const SensorModelOptions& sensor, double max_range,
                                                ThreadPool* pool = nullptr);

/// `bundle`'s grid and raycaster with a sensor model for `sensor` and `max_range` (the old model
/// offered as `previous`, so it may share its tables). Returns `bundle` itself when nothing
/// changed. Throws std::invalid_argument for bad options.
std::shared_ptr<const MapBundle> WithSensorModel(const std::shared_ptr<const MapBundle>& bundle,
                                                 const SensorModelOptions& sensor, double max_range,
                                                 ThreadPool* pool = nullptr);

/// True when a bundle built with (a, range_a) serves (b, range_b) without a new raycaster.
bool SameRaycaster(const MapBundleOptions& a, double range_a, const MapBundleOptions& b,
                   double range_b);

/// The raycasting method a bundle for `sensor` asks for: options.raycaster, except that a model
/// that does not raycast (SensorModelRegistration::raycasts false) gets ray_marching in place
/// of lut. Its raycaster then serves only the scan agreement and the fake scan (one pose per
/// scan), which need neither lut's table (hundreds of MiB on a large map) nor its build time.
std::string RaycasterFor(const MapBundleOptions& options, const SensorModelOptions& sensor);

/// True when `bundle`'s raycaster serves `options` at `max_range` [m] under the sensor model of
/// `sensor`. A model that does not raycast takes any method (a switch from the beam model
/// keeps its raycaster); the range, unknown policy, bins and cap must still match.
bool RaycasterServes(const MapBundle& bundle, const MapBundleOptions& options,
                     const SensorModelOptions& sensor, double max_range);

/// Field-wise equality (the sensor model must be rebuilt when two differ).
bool operator==(const SensorModelOptions& a, const SensorModelOptions& b);
inline bool operator!=(const SensorModelOptions& a, const SensorModelOptions& b) {
  return !(a == b);
}

}  // namespace racecar_mcl::core
