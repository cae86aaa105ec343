#include "bench_util.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace racecar_mcl {
namespace bench {

Flags::Flags(int argc, char** argv) {
  for (int i = 1; i < argc; ++i) {
    std::string a = argv[i];
    if (a.rfind("--", 0) != 0) throw std::invalid_argument("unexpected argument '" + a + "'");
    a = a.substr(2);
    const auto eq = a.find('=');
    if (eq != std::string::npos) {
      values_[a.substr(0, eq)] = a.substr(eq + 1);
    } else if (i + 1 < argc && std::string(argv[i + 1]).rfind("--", 0) != 0) {
      values_[a] = argv[++i];
    } else {
      values_[a] = "";
    }
  }
}

std::string Flags::Get(const std::string& name, const std::string& fallback) const {
  const auto it = values_.find(name);
  return it == values_.end() ? fallback : it->second;
}

double Flags::GetDouble(const std::string& name, double fallback) const {
  const auto it = values_.find(name);
  if (it == values_.end()) return fallback;
  try {
    return std::stod(it->second);
  } catch (const std::exception&) {
    throw std::invalid_argument("--" + name + " needs a number, got '" + it->second + "'");
  }
}

int Flags::GetInt(const std::string& name, int fallback) const {
  return static_cast<int>(std::lround(GetDouble(name, fallback)));
}

void Flags::Check(const std::vector<std::string>& known) const {
  for (const auto& kv : values_) {
    if (std::find(known.begin(), known.end(), kv.first) == known.end()) {
      throw std::invalid_argument("unknown flag --" + kv.first);
    }
  }
}

std::vector<std::string> Split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::stringstream in(s);
  std::string item;
  while (std::getline(in, item, sep)) {
    if (!item.empty()) out.push_back(item);
  }
  return out;
}

double Quantile(std::vector<double> values, double q) {
  if (values.empty()) return 0.0;
  std::sort(values.begin(), values.end());
  const size_t k = std::min(values.size() - 1,
                            static_cast<size_t>(std::ceil(q * values.size()) - (q > 0 ? 1 : 0)));
  return values[k];
}

JsonLine& JsonLine::Add(const std::string& key, const std::string& value) {
  std::string escaped;
  for (char c : value) {
    if (c == '"' || c == '\\') escaped += '\\';
    escaped += c;
  }
  body_ += (body_.empty() ? "" : ", ") + ("\"" + key + "\": \"" + escaped + "\"");
  return *this;
}

JsonLine& JsonLine::Add(const std::string& key, double value) {
  char buf[64];
  if (std::isfinite(value)) {
    std::snprintf(buf, sizeof(buf), "%.6g", value);
  } else {
    std::snprintf(buf, sizeof(buf), "null");  // JSON has no NaN or infinity
  }
  body_ += (body_.empty() ? "" : ", ") + ("\"" + key + "\": " + buf);
  return *this;
}

JsonLine& JsonLine::Add(const std::string& key, int64_t value) {
  body_ += (body_.empty() ? "" : ", ") + ("\"" + key + "\": " + std::to_string(value));
  return *this;
}

int Main(const char* name, int (*run)(int, char**), int argc, char** argv) {
  try {
    return run(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: %s\n", name, e.what());
    return 1;
  }
}

std::string CpuName() {
  std::ifstream in("/proc/cpuinfo");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("model name", 0) == 0) {
      const auto colon = line.find(':');
      if (colon != std::string::npos) return line.substr(colon + 2);
    }
  }
  return "unknown CPU";
}

}  // namespace bench
}  // namespace racecar_mcl
