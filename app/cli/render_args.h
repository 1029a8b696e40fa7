#pragma once
// What `parallax-cli render` hands to parallax-render (render_main.cpp), which it executes in its
// place: the parsed request as fixed arguments, behind a tag naming this version of the list.
#include <string>
#include <vector>

#include "base/error.h"

namespace parallax::cli {

struct RenderArgs {
  std::string source, out, view = "iso", mode = "auto";
  int width = 1024, height = 768, turntable = 0;
  double point_size = 2.0;
  bool cameras = true, verbose = false;

  static constexpr const char* kTag = "--parallax-render-args-1";

  std::vector<std::string> toArguments() const {
    return {kTag, source, out, view, mode, std::to_string(width), std::to_string(height), std::to_string(turntable),
            std::to_string(point_size), cameras ? "1" : "0", verbose ? "1" : "0"};
  }

  static RenderArgs fromArguments(int argc, char** argv) {
    if (argc != 12 || std::string(argv[1]) != kTag)
      throw Error("parallax-render", "is run by `parallax-cli render` (use that), or is from another build of Parallax");
    RenderArgs a;
    a.source = argv[2];
    a.out = argv[3];
    a.view = argv[4];
    a.mode = argv[5];
    a.width = std::stoi(argv[6]);
    a.height = std::stoi(argv[7]);
    a.turntable = std::stoi(argv[8]);
    a.point_size = std::stod(argv[9]);
    a.cameras = std::string(argv[10]) == "1";
    a.verbose = std::string(argv[11]) == "1";
    return a;
  }
};

}  // namespace parallax::cli
