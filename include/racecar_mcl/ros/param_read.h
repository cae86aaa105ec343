// Where parameters come from, and typed reads of them shared by the parameter loaders
// (params.cpp, sim_params.cpp): the node's private namespace on the parameter server, or a
// rosparam yaml file (mcl_replay runs without a master on the same cfg/*.yaml files). A
// parameter of the wrong type or an unknown choice is an error naming it.
#pragma once

#include <ros/node_handle.h>
#include <yaml-cpp/yaml.h>

#include <cstdint>
#include <initializer_list>
#include <stdexcept>
#include <string>
#include <vector>

namespace racecar_mcl {
namespace ros_glue {

/// A flat namespace of named parameters.
class ParamSource {
 public:
  virtual ~ParamSource() = default;
  virtual bool Has(const std::string& name) const = 0;
  /// False when the parameter exists with another type.
  virtual bool Get(const std::string& name, bool* v) const = 0;
  virtual bool Get(const std::string& name, int* v) const = 0;
  virtual bool Get(const std::string& name, double* v) const = 0;
  virtual bool Get(const std::string& name, std::string* v) const = 0;
  virtual bool Get(const std::string& name, std::vector<std::string>* v) const = 0;
  /// How to name a parameter in messages: "~particles", "particles in cfg/sim.yaml".
  virtual std::string Describe(const std::string& name) const = 0;
};

/// The private parameters of a node (`pnh` is its "~" handle). Integers read as doubles too,
/// as roscpp does.
class NodeHandleParams : public ParamSource {
 public:
  explicit NodeHandleParams(const ros::NodeHandle& pnh) : pnh_(pnh) {}
  bool Has(const std::string& name) const override { return pnh_.hasParam(name); }
  bool Get(const std::string& name, bool* v) const override { return pnh_.getParam(name, *v); }
  bool Get(const std::string& name, int* v) const override { return pnh_.getParam(name, *v); }
  bool Get(const std::string& name, double* v) const override { return pnh_.getParam(name, *v); }
  bool Get(const std::string& name, std::string* v) const override {
    return pnh_.getParam(name, *v);
  }
  bool Get(const std::string& name, std::vector<std::string>* v) const override {
    return pnh_.getParam(name, *v);
  }
  std::string Describe(const std::string& name) const override { return "~" + name; }

 private:
  const ros::NodeHandle& pnh_;
};

/// The top-level keys of a rosparam yaml file (cfg/sim.yaml). Types follow YAML: 4000 is an
/// integer (also read as a double), 0.5 a double, true a bool; a string must not look like a
/// number or a bool.
class YamlParams : public ParamSource {
 public:
  /// Throws std::runtime_error naming the file when it cannot be read or is not a mapping.
  explicit YamlParams(const std::string& path);
  /// From yaml text instead of a file (`what` names it in messages), e.g. command-line
  /// overrides "particles: 1000". Throws std::runtime_error like the constructor.
  static YamlParams FromText(const std::string& text, const std::string& what);
  bool Has(const std::string& name) const override;
  bool Get(const std::string& name, bool* v) const override;
  bool Get(const std::string& name, int* v) const override;
  bool Get(const std::string& name, double* v) const override;
  bool Get(const std::string& name, std::string* v) const override;
  bool Get(const std::string& name, std::vector<std::string>* v) const override;
  std::string Describe(const std::string& name) const override { return name + " in " + path_; }

 private:
  YamlParams() = default;
  void Check();
  std::string path_;
  YAML::Node root_;
};

/// `top` where it has a parameter, else `base` (command-line overrides over a file).
class LayeredParams : public ParamSource {
 public:
  LayeredParams(const ParamSource& top, const ParamSource& base) : top_(top), base_(base) {}
  bool Has(const std::string& name) const override { return top_.Has(name) || base_.Has(name); }
  bool Get(const std::string& name, bool* v) const override { return Pick(name).Get(name, v); }
  bool Get(const std::string& name, int* v) const override { return Pick(name).Get(name, v); }
  bool Get(const std::string& name, double* v) const override { return Pick(name).Get(name, v); }
  bool Get(const std::string& name, std::string* v) const override {
    return Pick(name).Get(name, v);
  }
  bool Get(const std::string& name, std::vector<std::string>* v) const override {
    return Pick(name).Get(name, v);
  }
  std::string Describe(const std::string& name) const override { return Pick(name).Describe(name); }

 private:
  const ParamSource& Pick(const std::string& name) const { return top_.Has(name) ? top_ : base_; }
  const ParamSource& top_;
  const ParamSource& base_;
};

/// Reads `name` into `value` if set; a parameter of the wrong type is an error, not a silent
/// default.
template <class T>
void Read(const ParamSource& src, const std::string& name, T* value) {
  if (!src.Has(name)) return;
  T v;
  if (!src.Get(name, &v)) {
    throw std::invalid_argument("parameter " + src.Describe(name) + " has the wrong type");
  }
  *value = v;
}

inline void Read(const ParamSource& src, const std::string& name, uint64_t* value) {
  int v = static_cast<int>(*value);
  Read(src, name, &v);
  if (v < 0) throw std::invalid_argument("parameter " + src.Describe(name) + " must be >= 0");
  *value = static_cast<uint64_t>(v);
}

inline std::string ReadChoice(const ParamSource& src, const std::string& name,
                              const std::string& current,
                              std::initializer_list<const char*> choices) {
  std::string v = current;
  Read(src, name, &v);
  for (const char* c : choices) {
    if (v == c) return v;
  }
  std::string all;
  for (const char* c : choices) all += (all.empty() ? "" : ", ") + std::string(c);
  throw std::invalid_argument("parameter " + src.Describe(name) + " is '" + v +
                              "', expected one of " + all);
}

}  // namespace ros_glue
}  // namespace racecar_mcl
