#pragma once
// Offscreen rendering of a scene to an image, used by `parallax-cli render`, reports and headless
// tests. The OpenGL context is created by the caller's executable (OSMesa in parallax-cli); this
// code only needs a vtkGenericOpenGLRenderWindow on a current context.
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "scene/scene_builder.h"

namespace parallax {

struct RenderRequest {
  int width = 1024, height = 768;
  std::string view = "iso";
  SceneStyle style;
  std::string mode = "auto";         // points | shaded | textured | wireframe | holes | auto
  const DisplayMesh* mesh = nullptr;  // shown unless mode is points
  int turntable = 0;                  // > 0: this many frames, turning once around the scene's up axis
  std::optional<Eigen::Vector3d> up;  // the model's up where known (loadSceneSource), else estimated
};

// Makes a GL context of the given size current and returns true; supplied by the executable.
using MakeContextCurrent = std::function<bool(int width, int height)>;

// Renders rec and writes a PNG (atomically); with req.turntable = N, N frames beside it named
// NAME_000.png ... (turned 360/N degrees each). Returns the files written. Throws Error on failure.
std::vector<std::filesystem::path> renderToPng(const Reconstruction& rec, const RenderRequest& req,
                                               const MakeContextCurrent& make_current, const std::filesystem::path& out_png);
// The frame files of a turntable: out_png's stem + _000 ... + .png, in out_png's folder.
std::filesystem::path turntableFrame(const std::filesystem::path& out_png, int frame);

}  // namespace parallax
