// `parallax-cli render`: executes parallax-render (render_main.cpp) in this process's place, with
// the parsed request; its output, messages and exit status are the command's.
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>

#include "base/error.h"
#include "commands.h"
#include "render_args.h"

namespace parallax::cli {

namespace fs = std::filesystem;

namespace {

// Looked for in $PARALLAX_MODULE_DIR, then in ../lib/parallax beside this executable (the build
// tree and the installed layout), where the meshing module lives too.
fs::path rendererPath() {
  std::vector<fs::path> dirs;
  if (const char* env = std::getenv("PARALLAX_MODULE_DIR"); env && *env) dirs.emplace_back(env);
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) dirs.push_back(exe.parent_path().parent_path() / "lib" / "parallax");
  std::string where;
  for (const auto& d : dirs) {
    if (fs::exists(d / "parallax-render", ec)) return d / "parallax-render";
    where += " " + d.string();
  }
  throw Error("parallax-render", "the offscreen renderer is missing: not found in" + where + " (reinstall Parallax, or set PARALLAX_MODULE_DIR)");
}

}  // namespace

int cmdRender(const std::string& source, const std::string& out, const std::string& view, int width, int height,
              double point_size, bool cameras, bool verbose, const std::string& mode, int turntable) {
  RenderArgs args;
  args.source = source;
  args.out = out;
  args.view = view;
  args.mode = mode;
  args.width = width;
  args.height = height;
  args.turntable = turntable;
  args.point_size = point_size;
  args.cameras = cameras;
  args.verbose = verbose;
  const fs::path renderer = rendererPath();
  std::vector<std::string> list = args.toArguments();
  list.insert(list.begin(), renderer.string());
  std::vector<char*> argv;
  for (auto& a : list) argv.push_back(a.data());
  argv.push_back(nullptr);
  std::fflush(stdout);
  std::fflush(stderr);
  execv(renderer.c_str(), argv.data());
  throw Error(renderer.string(), std::string("cannot be started (") + std::strerror(errno) + "): reinstall Parallax");
}

}  // namespace parallax::cli
