// A main() for a fuzz harness without libFuzzer: replays files through LLVMFuzzerTestOneInput,
// so the harnesses build with gcc and the committed seed corpus runs under ctest.
//   <harness>_replay PATH...                    replay every file (directories: their files)
//   <harness>_replay --check-seeds DIR [PATH...] also require DIR to hold the encoder's seeds
//   <harness>_replay --write-seeds DIR          write the encoder's seeds into DIR
// Exit status 1 when a seed is missing or stale, or a file named valid_* was rejected; an
// invariant violation aborts.
#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size);

namespace {

namespace fs = std::filesystem;

std::vector<uint8_t> ReadFile(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::vector<uint8_t>((std::istreambuf_iterator<char>(in)),
                              std::istreambuf_iterator<char>());
}

int WriteSeeds(const fs::path& dir) {
  fs::create_directories(dir);
  for (const auto& seed : FuzzSeeds()) {
    std::ofstream out(dir / seed.name, std::ios::binary);
    out.write(reinterpret_cast<const char*>(seed.bytes.data()),
              static_cast<std::streamsize>(seed.bytes.size()));
    std::printf("wrote %s (%zu bytes)\n", (dir / seed.name).c_str(), seed.bytes.size());
  }
  return 0;
}

int CheckSeeds(const fs::path& dir) {
  int bad = 0;
  for (const auto& seed : FuzzSeeds()) {
    if (ReadFile(dir / seed.name) != seed.bytes) {
      std::printf("seed %s in %s is missing or differs from the encoder's (--write-seeds)\n",
                  seed.name.c_str(), dir.c_str());
      ++bad;
    }
  }
  return bad;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<fs::path> files;
  int failures = 0;
  for (int k = 1; k < argc; ++k) {
    const std::string arg = argv[k];
    if ((arg == "--write-seeds" || arg == "--check-seeds") && k + 1 < argc) {
      const fs::path dir = argv[++k];
      if (arg == "--write-seeds") return WriteSeeds(dir);
      failures += CheckSeeds(dir);
      files.push_back(dir);
      continue;
    }
    files.push_back(arg);
  }
  std::vector<fs::path> inputs;
  for (const fs::path& p : files) {
    if (fs::is_directory(p)) {
      for (const auto& e : fs::directory_iterator(p)) {
        if (e.is_regular_file()) inputs.push_back(e.path());
      }
    } else {
      inputs.push_back(p);
    }
  }
  std::sort(inputs.begin(), inputs.end());
  if (inputs.empty()) {
    std::printf("no inputs\n");
    return 1;
  }
  for (const fs::path& path : inputs) {
    const std::vector<uint8_t> bytes = ReadFile(path);
    racecar_mcl::fuzz::SetOutcome(false, "no outcome recorded");
    LLVMFuzzerTestOneInput(bytes.data(), bytes.size());
    const auto& outcome = racecar_mcl::fuzz::LastOutcome();
    const bool must_accept = path.filename().string().rfind("valid_", 0) == 0;
    const bool ok = outcome.accepted || !must_accept;
    std::printf("%-40s %5zu bytes  %s: %s%s\n", path.filename().c_str(), bytes.size(),
                outcome.accepted ? "accepted" : "rejected", outcome.detail.c_str(),
                ok ? "" : "  <- a valid_ seed must be accepted");
    failures += !ok;
  }
  std::printf("%zu inputs replayed, %d failures\n", inputs.size(), failures);
  return failures == 0 ? 0 : 1;
}
