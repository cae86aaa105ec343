#include "racecar_mcl/core/map_bundle_build.h"

#include <chrono>
#include <stdexcept>

namespace racecar_mcl::core {

namespace {

double SecondsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

bool SlowToBuild(const std::string& method) { return method == "lut" || method == "pcddt"; }

std::string InterimRaycaster(const OccupancyGrid& grid, const MapBundleOptions& options,
                             const SensorModelOptions& sensor, double max_range) {
  if (options.interim_raycaster == "none" || grid.cell_count() <= kInterimMinCells) return "";
  const std::string method = ChooseRaycaster(grid, options, sensor, max_range);
  if (!SlowToBuild(method) || method == options.interim_raycaster) return "";
  return options.interim_raycaster;
}

void BuildMapBundleStaged(std::shared_ptr<const OccupancyGrid> grid,
                          const MapBundleOptions& options, const SensorModelOptions& sensor,
                          double max_range, bool interim, const MapBundleSink& sink,
                          ThreadPool* pool) {
  options.Validate();
  if (!grid) throw std::invalid_argument("map bundle: no map");
  const std::string stand_in = interim ? InterimRaycaster(*grid, options, sensor, max_range) : "";
  if (!stand_in.empty()) {
    MapBundleOptions quick = options;
    quick.raycaster = stand_in;
    const auto t0 = std::chrono::steady_clock::now();
    auto bundle =
        std::make_shared<MapBundle>(*BuildMapBundle(grid, quick, sensor, max_range, pool));
    const double seconds = SecondsSince(t0);
    // Named for what is coming, so that a reconfiguration prepared on it judges by that.
    bundle->options = options;
    bundle->options.raycaster = RaycasterFor(options, sensor);
    bundle->interim = true;
    bundle->note = "interim: " + stand_in + " serves until " +
                   ChooseRaycaster(*grid, options, sensor, max_range) + " is built";
    sink(bundle, seconds);
  }
  const auto t0 = std::chrono::steady_clock::now();
  auto bundle = BuildMapBundle(std::move(grid), options, sensor, max_range, pool);
  sink(bundle, SecondsSince(t0));
}

BackgroundMapBuild::BackgroundMapBuild(std::shared_ptr<const OccupancyGrid> grid,
                                       const MapBundleOptions& options,
                                       const SensorModelOptions& sensor, double max_range,
                                       bool interim, int threads) {
  if (threads < 0) throw std::invalid_argument("map build: threads must be >= 0");
  thread_ = std::thread([this, grid, options, sensor, max_range, interim, threads] {
    try {
      ThreadPool pool(threads);
      BuildMapBundleStaged(
          grid, options, sensor, max_range, interim,
          [this](std::shared_ptr<const MapBundle> bundle, double seconds) {
            std::lock_guard<std::mutex> lock(mutex_);
            built_.push_back(Built{bundle->method, bundle->interim, seconds});
            waiting_ = std::move(bundle);
            cv_.notify_all();
          },
          &pool);
    } catch (...) {
      std::lock_guard<std::mutex> lock(mutex_);
      error_ = std::current_exception();
    }
    std::lock_guard<std::mutex> lock(mutex_);
    done_ = true;
    cv_.notify_all();
  });
}

BackgroundMapBuild::~BackgroundMapBuild() {
  if (thread_.joinable()) thread_.join();
}

std::shared_ptr<const MapBundle> BackgroundMapBuild::TakeLocked() {
  if (waiting_) return std::move(waiting_);
  if (error_) {
    std::exception_ptr e = error_;
    error_ = nullptr;
    std::rethrow_exception(e);
  }
  return nullptr;
}

std::shared_ptr<const MapBundle> BackgroundMapBuild::Take() {
  std::lock_guard<std::mutex> lock(mutex_);
  return TakeLocked();
}

std::shared_ptr<const MapBundle> BackgroundMapBuild::WaitAndTake() {
  std::unique_lock<std::mutex> lock(mutex_);
  cv_.wait(lock, [this] { return waiting_ || done_; });
  return TakeLocked();
}

std::shared_ptr<const MapBundle> BackgroundMapBuild::WaitDoneAndTake() {
  std::unique_lock<std::mutex> lock(mutex_);
  cv_.wait(lock, [this] { return done_; });
  return TakeLocked();
}

bool BackgroundMapBuild::done() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return done_;
}

std::vector<BackgroundMapBuild::Built> BackgroundMapBuild::built() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return built_;
}

}  // namespace racecar_mcl::core
