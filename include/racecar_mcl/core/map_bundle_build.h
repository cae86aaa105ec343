// A map bundle built in stages: when the raycaster takes seconds to build (a full lut: 4-5 s on
// the 1.7 M-cell basement_fixed map), a bundle with a raycaster quick to build (cddt: 0.15 s)
// comes first and serves until the full one is ready; the caller swaps each finished bundle in
// between two updates, the path a new map takes (LocalizerCore::SetMap).
#pragma once

#include <condition_variable>
#include <exception>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "racecar_mcl/core/map_bundle.h"

namespace racecar_mcl::core {

/// Grids of more cells than this get an interim raycaster while a slow one builds. lut builds
/// at about 0.36 M cells per second here (basement_fixed: 1.69 M cells in 4.7 s); on maps up to
/// this size (maps/basement.yaml: 1 M cells, the rostests' maps) the wait is short and the
/// start stays as reproducible as before.
constexpr int64_t kInterimMinCells = int64_t{1} << 20;

/// True for the methods that take seconds to build on a basement-size map: lut and pcddt.
bool SlowToBuild(const std::string& method);

/// The interim method of a bundle of `grid` for `options`, `sensor` and `max_range` [m]:
/// options.interim_raycaster when the method chosen (ChooseRaycaster) is slow to build, the grid
/// has more than kInterimMinCells cells and the method differs from it; "" when there is none
/// (interim_raycaster none; tiled_lut after lut's fallback, cddt, ray_marching, ...: quick to
/// build).
std::string InterimRaycaster(const OccupancyGrid& grid, const MapBundleOptions& options,
                             const SensorModelOptions& sensor, double max_range);

/// Receives each finished bundle and how long it took to build [s] (its own build only).
using MapBundleSink = std::function<void(std::shared_ptr<const MapBundle> bundle, double seconds)>;

/// Builds `grid`'s bundle on the calling thread and hands it to `sink`; with `interim` and an
/// InterimRaycaster, first a bundle of the interim method (MapBundle::interim, its note says
/// what it stands in for). A bundle is handed over only once it is built completely. Throws
/// like BuildMapBundle (an interim bundle handed over before stays valid).
void BuildMapBundleStaged(std::shared_ptr<const OccupancyGrid> grid,
                          const MapBundleOptions& options, const SensorModelOptions& sensor,
                          double max_range, bool interim, const MapBundleSink& sink,
                          ThreadPool* pool = nullptr);

/// BuildMapBundleStaged on a thread of its own; the finished bundles wait in a one-slot mailbox
/// (a newer one replaces one not taken) for the update thread, which takes them between two
/// updates. Thread-safe.
class BackgroundMapBuild {
 public:
  /// One bundle handed over.
  struct Built {
    std::string method;  ///< MapBundle::method
    bool interim = false;
    double seconds = 0.0;  ///< [s] its build
  };

  /// Starts the build (`threads` for its tables, as ThreadPool; 1: the build thread alone).
  BackgroundMapBuild(std::shared_ptr<const OccupancyGrid> grid, const MapBundleOptions& options,
                     const SensorModelOptions& sensor, double max_range, bool interim,
                     int threads = 1);
  /// Waits for the build.
  ~BackgroundMapBuild();
  BackgroundMapBuild(const BackgroundMapBuild&) = delete;
  BackgroundMapBuild& operator=(const BackgroundMapBuild&) = delete;

  /// The newest bundle handed over and not taken yet, else null; never blocks. Rethrows the
  /// build's exception (once) when it failed and no bundle is waiting.
  std::shared_ptr<const MapBundle> Take();
  /// Blocks until a bundle waits or the build is done, then Take().
  std::shared_ptr<const MapBundle> WaitAndTake();
  /// Blocks until the build is done, then Take() (null when its last bundle was taken).
  std::shared_ptr<const MapBundle> WaitDoneAndTake();
  /// The build has handed over its last bundle (or failed).
  bool done() const;
  /// The bundles handed over so far, in order.
  std::vector<Built> built() const;

 private:
  std::shared_ptr<const MapBundle> TakeLocked();
  mutable std::mutex mutex_;
  std::condition_variable cv_;
  std::shared_ptr<const MapBundle> waiting_;
  std::vector<Built> built_;
  std::exception_ptr error_;
  bool done_ = false;
  std::thread thread_;
};

}  // namespace racecar_mcl::core
