#pragma once
// libFuzzer harnesses hand the loaders files, as users and other programs do: each input is
// written to a scratch file (or split into the files of a folder) that the loader then reads.
// A loader may refuse an input only with parallax::Error (a message naming the file); any other
// exception, a crash, a leak or undefined behaviour is a finding.
#include <unistd.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

namespace parallax::fuzz {

inline std::filesystem::path scratchDir() {
  static const std::filesystem::path dir = [] {
    auto d = std::filesystem::temp_directory_path() / ("parallax-fuzz-" + std::to_string(::getpid()));
    std::filesystem::create_directories(d);
    return d;
  }();
  return dir;
}

inline std::filesystem::path writeInput(const std::string& name, const uint8_t* data, size_t size) {
  const auto p = scratchDir() / name;
  std::ofstream(p, std::ios::binary | std::ios::trunc).write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  return p;
}

// Splits the input at each "\n====\n" into parts (the files of one folder).
inline std::vector<std::string> splitParts(const uint8_t* data, size_t size, size_t parts) {
  const std::string all(reinterpret_cast<const char*>(data), size);
  std::vector<std::string> out;
  size_t start = 0;
  while (out.size() + 1 < parts) {
    const size_t at = all.find("\n====\n", start);
    if (at == std::string::npos) break;
    out.push_back(all.substr(start, at - start));
    start = at + 6;
  }
  out.push_back(all.substr(start));
  out.resize(parts);
  return out;
}

inline void writeText(const std::filesystem::path& p, const std::string& s) {
  std::ofstream(p, std::ios::binary | std::ios::trunc) << s;
}

}  // namespace parallax::fuzz
