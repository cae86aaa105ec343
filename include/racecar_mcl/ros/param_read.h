// Typed reads of private ROS parameters shared by the parameter loaders (params.cpp,
// sim_params.cpp): a parameter of the wrong type or an unknown choice is an error naming it.
#pragma once

#include <ros/node_handle.h>

#include <cstdint>
#include <initializer_list>
#include <stdexcept>
#include <string>

namespace racecar_mcl {
namespace ros_glue {

/// Reads `name` into `value` if set; a parameter of the wrong type is an error, not a silent
/// default.
template <class T>
void Read(const ros::NodeHandle& pnh, const std::string& name, T* value) {
  if (!pnh.hasParam(name)) return;
  T v;
  if (!pnh.getParam(name, v)) {
    throw std::invalid_argument("parameter ~" + name + " has the wrong type");
  }
  *value = v;
}

inline void Read(const ros::NodeHandle& pnh, const std::string& name, uint64_t* value) {
  int v = static_cast<int>(*value);
  Read(pnh, name, &v);
  if (v < 0) throw std::invalid_argument("parameter ~" + name + " must be >= 0");
  *value = static_cast<uint64_t>(v);
}

inline std::string ReadChoice(const ros::NodeHandle& pnh, const std::string& name,
                              const std::string& current,
                              std::initializer_list<const char*> choices) {
  std::string v = current;
  Read(pnh, name, &v);
  for (const char* c : choices) {
    if (v == c) return v;
  }
  std::string all;
  for (const char* c : choices) all += (all.empty() ? "" : ", ") + std::string(c);
  throw std::invalid_argument("parameter ~" + name + " is '" + v + "', expected one of " + all);
}

}  // namespace ros_glue
}  // namespace racecar_mcl
