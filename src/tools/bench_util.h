// Small helpers shared by the benchmark programs: flags, timing, statistics, JSON lines.
#pragma once

#include <chrono>
#include <map>
#include <string>
#include <vector>

namespace racecar_mcl {
namespace bench {

/// `--name value` and `--flag` arguments. Unknown names are rejected by Check().
class Flags {
 public:
  Flags(int argc, char** argv);
  std::string Get(const std::string& name, const std::string& fallback) const;
  double GetDouble(const std::string& name, double fallback) const;
  int GetInt(const std::string& name, int fallback) const;
  bool Has(const std::string& name) const { return values_.count(name) > 0; }
  /// Throws std::invalid_argument naming any flag not in `known`.
  void Check(const std::vector<std::string>& known) const;

 private:
  std::map<std::string, std::string> values_;
};

/// Splits "a,b,c" into {"a", "b", "c"}.
std::vector<std::string> Split(const std::string& s, char sep = ',');

/// Seconds since an arbitrary start, monotonic.
inline double Now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

/// The q-quantile (0..1) of values (nearest rank); 0 for no values.
double Quantile(std::vector<double> values, double q);

/// Builds one JSON object line: {"key": value, ...} in insertion order; a non-finite double is
/// null.
class JsonLine {
 public:
  JsonLine& Add(const std::string& key, const std::string& value);
  JsonLine& Add(const std::string& key, const char* value) { return Add(key, std::string(value)); }
  JsonLine& Add(const std::string& key, double value);
  JsonLine& Add(const std::string& key, int64_t value);
  JsonLine& Add(const std::string& key, int value) { return Add(key, int64_t{value}); }
  std::string str() const { return "{" + body_ + "}"; }

 private:
  std::string body_;
};

/// Runs a benchmark's body, turning an exception into a message on stderr and exit code 1.
int Main(const char* name, int (*run)(int, char**), int argc, char** argv);

/// A short description of this machine's CPU (from /proc/cpuinfo) for benchmark records.
std::string CpuName();

}  // namespace bench
}  // namespace racecar_mcl
