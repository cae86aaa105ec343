#include "racecar_mcl/ros/localizer_map_loader.h"

#include <nav_msgs/OccupancyGrid.h>

#include "racecar_mcl/core/map_bundle_build.h"
#include "racecar_mcl/core/map_loader.h"
#include "racecar_mcl/core/thread_pool.h"
#include "racecar_mcl/ros/conversions.h"

namespace racecar_mcl::ros_bridge {

LocalizerMapLoader::LocalizerMapLoader(LocalizerMailbox* mailbox,
                                       LocalizerDiagnostics::Counters* counters)
    : mailbox_(mailbox), counters_(counters) {}

void LocalizerMapLoader::LoadFileAsync(ros::NodeHandle nh, const std::string& path,
                                       const std::string& frame,
                                       const core::LocalizerOptions& options) {
  std::lock_guard<std::mutex> lock(mutex_);
  map_pub_ = nh.advertise<nav_msgs::OccupancyGrid>("map", 1, /*latch=*/true);
  if (thread_.joinable()) thread_.join();
  // `options` is a copy: the reconfigure callback may replace the mailbox's during the build.
  thread_ = std::thread([this, path, frame, options] {
    try {
      auto grid = std::make_shared<const core::OccupancyGrid>(core::LoadMap(path));
      nav_msgs::OccupancyGrid msg;
      ToOccupancyGridMsg(*grid, frame, &msg);
      msg.header.stamp = ros::Time::now();
      map_pub_.publish(msg);
      BuildAndHandOver(grid, options, path);
    } catch (const std::exception& e) {
      ++counters_->maps_rejected;
      ROS_ERROR("racecar_mcl: cannot load map %s: %s", path.c_str(), e.what());
    }
  });
}

void LocalizerMapLoader::BuildAsync(std::shared_ptr<const core::OccupancyGrid> grid,
                                    const core::LocalizerOptions& options,
                                    const std::string& source) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (thread_.joinable()) thread_.join();
  thread_ = std::thread([this, grid, options, source] { BuildAndHandOver(grid, options, source); });
}

void LocalizerMapLoader::Join() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (thread_.joinable()) thread_.join();
}

void LocalizerMapLoader::BuildAndHandOver(const std::shared_ptr<const core::OccupancyGrid>& grid,
                                          const core::LocalizerOptions& options,
                                          const std::string& source) {
  try {
    core::ThreadPool pool(2);
    // A raycaster slow to build (lut) is preceded by an interim one that serves meanwhile; the
    // worker swaps each bundle in between two updates, as it does a new map.
    core::BuildMapBundleStaged(
        grid, options.map, options.sensor, options.scan.max_range, /*interim=*/true,
        [&](std::shared_ptr<const core::MapBundle> bundle, double seconds) {
          ROS_INFO(
              "racecar_mcl: map from %s: %d x %d cells at %.3f m, %s built in %.2f s "
              "(%.0f MB)%s%s%s",
              source.c_str(), grid->width(), grid->height(), grid->resolution(),
              bundle->method.c_str(), seconds, bundle->caster->memory_bytes() / 1e6,
              bundle->note.empty() ? "" : "; ", bundle->note.c_str(),
              bundle->interim ? "" : "; swapped in at the next update");
          mailbox_->PostMap(bundle);
        },
        &pool);
  } catch (const std::exception& e) {
    ++counters_->maps_rejected;
    ROS_ERROR("racecar_mcl: cannot build the raycaster for the map from %s: %s", source.c_str(),
              e.what());
  }
}

}  // namespace racecar_mcl::ros_bridge
