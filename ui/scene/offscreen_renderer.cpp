#include "scene/offscreen_renderer.h"

#include <algorithm>
#include <cstdio>

#include <vtkCamera.h>
#include <vtkGenericOpenGLRenderWindow.h>
#include <vtkPNGWriter.h>
#include <vtkRenderer.h>
#include <vtkSmartPointer.h>
#include <vtkWindowToImageFilter.h>

#include "base/atomic_file.h"
#include "base/error.h"

namespace parallax {

std::filesystem::path turntableFrame(const std::filesystem::path& out_png, int frame) {
  char suffix[16];
  std::snprintf(suffix, sizeof suffix, "_%03d.png", frame);
  return out_png.parent_path() / (out_png.stem().string() + suffix);
}

std::vector<std::filesystem::path> renderToPng(const Reconstruction& rec, const RenderRequest& req,
                                               const MakeContextCurrent& make_current, const std::filesystem::path& out_png) {
  if (!make_current(req.width, req.height)) throw Error("offscreen rendering", "could not create an OpenGL context");
  auto window = vtkSmartPointer<vtkGenericOpenGLRenderWindow>::New();
  window->SetSize(req.width, req.height);
  window->SetOwnContext(false);
  window->SetIsCurrent(true);
  window->SetReadyForRendering(true);
  window->SetMultiSamples(0);
  auto renderer = vtkSmartPointer<vtkRenderer>::New();
  window->AddRenderer(renderer);
  SceneBuilder scene(renderer);
  scene.setStyle(req.style);
  scene.show(rec, {}, req.up);
  if (req.mesh) scene.showMesh(*req.mesh, req.mode);
  scene.setView(req.view);
  ensureWritableDir(out_png.parent_path().empty() ? std::filesystem::path(".") : out_png.parent_path());
  const int frames = std::max(1, req.turntable);
  std::vector<std::filesystem::path> written;
  for (int f = 0; f < frames; ++f) {
    if (f > 0) {
      // Turn about the view's up (the scene's up, set by setView) around the focal point.
      renderer->GetActiveCamera()->Azimuth(360.0 / frames);
      renderer->ResetCameraClippingRange();
    }
    window->Render();
    auto grab = vtkSmartPointer<vtkWindowToImageFilter>::New();
    grab->SetInput(window);
    grab->SetInputBufferTypeToRGB();
    grab->ReadFrontBufferOff();
    grab->Update();
    const std::filesystem::path target = req.turntable > 0 ? turntableFrame(out_png, f) : out_png;
    const std::filesystem::path tmp = tempPathFor(target).string() + ".png";
    auto writer = vtkSmartPointer<vtkPNGWriter>::New();
    writer->SetFileName(tmp.c_str());
    writer->SetInputConnection(grab->GetOutputPort());
    writer->Write();
    if (!std::filesystem::exists(tmp)) throw Error(target.string(), "could not write the PNG");
    commitAtomic(tmp, target);
    written.push_back(target);
  }
  return written;
}

}  // namespace parallax
