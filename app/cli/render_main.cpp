// parallax-render: `parallax-cli render`'s offscreen renderer, the viewport's scene through OSMesa
// with no X server and no DISPLAY. A program of its own, which parallax-cli executes in its place
// (render_command.cpp): VTK and OSMesa bring about 70 shared libraries, and linking them into
// parallax-cli cost every command 0.13 s at start.
// Debian's VTK is built for GLX only; its GLEW looks GL functions up through glXGetProcAddress*,
// so this executable (and only this one: the GUI renders through GLX) answers those from OSMesa.
#include <GL/osmesa.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <vector>

#include <vtkLogger.h>

#include "base/error.h"
#include "base/log.h"
#include "render_args.h"
#include "scene/offscreen_renderer.h"

extern "C" {
using ParallaxGlProc = void (*)();
ParallaxGlProc glXGetProcAddressARB(const unsigned char* name) {
  return reinterpret_cast<ParallaxGlProc>(OSMesaGetProcAddress(reinterpret_cast<const char*>(name)));
}
ParallaxGlProc glXGetProcAddress(const unsigned char* name) { return glXGetProcAddressARB(name); }
}

namespace parallax::cli {

namespace {
struct OsMesaContext {
  OSMesaContext ctx = nullptr;
  std::vector<unsigned char> buffer;
  ~OsMesaContext() {
    if (ctx) OSMesaDestroyContext(ctx);
  }
  bool makeCurrent(int w, int h) {
    if (!ctx) {
      const int attribs[] = {OSMESA_FORMAT, OSMESA_RGBA, OSMESA_DEPTH_BITS, 24, OSMESA_STENCIL_BITS, 0,
                             OSMESA_ACCUM_BITS, 0, OSMESA_PROFILE, OSMESA_CORE_PROFILE,
                             OSMESA_CONTEXT_MAJOR_VERSION, 3, OSMESA_CONTEXT_MINOR_VERSION, 2, 0};
      ctx = OSMesaCreateContextAttribs(attribs, nullptr);
      if (!ctx) return false;
    }
    buffer.assign(static_cast<size_t>(w) * h * 4, 0);
    return OSMesaMakeCurrent(ctx, buffer.data(), GL_UNSIGNED_BYTE, w, h) == GL_TRUE;
  }
};

void render(const RenderArgs& args) {
  const std::string& source = args.source;
  const std::string& out = args.out;
  const std::string& view = args.view;
  const std::string& mode = args.mode;
  const int width = args.width, height = args.height, turntable = args.turntable;
  DisplayMesh mesh;
  if (mode != "points") mesh = loadDisplayMesh(source);
  if (mode != "points" && mode != "auto" && !mesh.present())
    throw Error(source, "has no mesh to draw " + mode + " (run mesh first, or use --mode points)");
  Reconstruction rec;
  std::optional<Eigen::Vector3d> up;
  try {
    rec = loadSceneSource(source, nullptr, &up);
  } catch (const Error&) {
    if (!mesh.present()) throw;  // a mesh file alone is fine
  }
  if (rec.points.empty() && !mesh.present()) throw Error(source, "the model has no points to render");
  RenderRequest req;
  req.mode = mode;
  req.mesh = mesh.present() ? &mesh : nullptr;
  req.width = width;
  req.height = height;
  req.view = view;
  req.style.point_size = args.point_size;
  req.style.show_cameras = args.cameras;
  req.turntable = turntable;
  req.up = up;
  OsMesaContext gl;
  // VTK reports "GLEW could not be initialized" on OSMesa and then renders fine (see NOTES.md);
  // keep VTK's own log quiet unless asked for (-v).
  if (!args.verbose) vtkLogger::SetStderrVerbosity(vtkLogger::VERBOSITY_OFF);
  const auto files = renderToPng(rec, req, [&](int w, int h) { return gl.makeCurrent(w, h); }, out);
  if (turntable > 0)
    std::printf("Turntable: %d frames, %s ... %s (a video: ffmpeg -framerate 24 -i %s_%%03d.png turntable.mp4)\n", turntable,
                files.front().string().c_str(), files.back().string().c_str(),
                (std::filesystem::path(out).parent_path() / std::filesystem::path(out).stem()).string().c_str());
  if (mesh.present())
    std::printf("Rendered the mesh %s (%zu faces, %s) and %d cameras to %s (%dx%d, view %s)\n", mesh.file.string().c_str(),
                mesh.mesh.faces.size(), mode == "auto" ? (mesh.mesh.hasTexture() ? "textured" : "shaded") : mode.c_str(),
                rec.numRegistered(), files.front().string().c_str(), width, height, view.c_str());
  else
    std::printf("Rendered %zu points and %d cameras to %s (%dx%d, view %s)\n", rec.points.size(), rec.numRegistered(),
                files.front().string().c_str(), width, height, view.c_str());
}

}  // namespace

}  // namespace parallax::cli

int main(int argc, char** argv) {
  using namespace parallax;
  try {
    const cli::RenderArgs args = cli::RenderArgs::fromArguments(argc, argv);
    setLogLevel(args.verbose ? LogLevel::Debug : LogLevel::Info);
    cli::render(args);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "\nerror: %s\n", e.what());
    return 1;
  }
}
