// `parallax-cli render`: the viewport's scene through OSMesa, with no X server and no DISPLAY.
// Debian's VTK is built for GLX only; its GLEW looks GL functions up through glXGetProcAddress*,
// so this executable (and only this one: the GUI renders through GLX) answers those from OSMesa.
#include <GL/osmesa.h>

#include <cstdio>
#include <filesystem>
#include <vector>

#include <vtkLogger.h>

#include "base/error.h"
#include "base/log.h"
#include "commands.h"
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
}  // namespace

int cmdRender(const std::string& source, const std::string& out, const std::string& view, int width, int height,
              double point_size, bool cameras, bool verbose, const std::string& mode, int turntable) {
  DisplayMesh mesh;
  if (mode != "points") mesh = loadDisplayMesh(source);
  if (mode != "points" && mode != "auto" && !mesh.present())
    throw Error(source, "has no mesh to draw " + mode + " (run mesh first, or use --mode points)");
  Reconstruction rec;
  try {
    rec = loadSceneSource(source);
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
  req.style.point_size = point_size;
  req.style.show_cameras = cameras;
  req.turntable = turntable;
  OsMesaContext gl;
  // VTK reports "GLEW could not be initialized" on OSMesa and then renders fine (see NOTES.md);
  // keep VTK's own log quiet unless asked for (-v).
  if (!verbose) vtkLogger::SetStderrVerbosity(vtkLogger::VERBOSITY_OFF);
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
  return kOk;
}

}  // namespace parallax::cli
