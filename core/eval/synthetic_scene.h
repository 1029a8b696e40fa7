#pragma once
// The built-in sample: a small scene of textured objects (boxes, spheres, a ground disc) rendered
// by our own ray caster from a ring of cameras with known poses. Writes images/, and gt/ with the
// true cameras (COLMAP text) and the scene description, so tests know the answer.
#include <filesystem>

#include <Eigen/Core>
#include <vector>

#include "base/progress.h"
#include "scene/reconstruction.h"

namespace parallax {

enum class SampleScene {
  Objects,        // colourful, high-contrast textures under a sky
  SparseTexture,  // the same objects with faint textures, on a black background and a black ground
};

struct SampleOptions {
  int views = 24;
  int width = 640, height = 480;
  double focal = 620;     // pixels
  double radius = 3.2;    // camera ring radius (scene units)
  double height_z = 1.6;  // camera height above the ground
  int supersample = 2;    // per axis
  unsigned seed = 7;
  // Horizontal field of view (degrees; 0: the one `focal` gives). A narrower lens is a longer
  // focal length, and the ring moves back so that the scene fills the frame as before.
  double fov_deg = 0;
  double exposure = 1.0;  // rendered grey levels scaled by this (0.05..1: a darker photo, 8 bits all the same)
  SampleScene scene = SampleScene::Objects;
  // Clutter beyond the camera ring (boxes and a ball, listed apart in gt/scene.json): what a
  // region of interest leaves out. sampleSurfaceDistance knows the objects only.
  bool clutter = false;
  // Throws Error naming the field when a value is one the algorithm cannot work with.
  void check() const;
};

// The focal length (pixels) and the ring's scale (1 for the given focal) of these options.
double sampleFocal(const SampleOptions& options);
double sampleRingScale(const SampleOptions& options);

// Returns the number of images written.
int writeSyntheticSample(const std::filesystem::path& dir, const SampleOptions& options, const Progress& progress);

// The sample's true surface (the scene of writeSyntheticSample with this seed), for judging dense
// clouds: the distance of a point to the nearest surface, and surface points where the cameras
// of `views` (registered images, pinhole or not) see it, one ray every pixel_step pixels.
double sampleSurfaceDistance(const Eigen::Vector3d& p, unsigned seed = SampleOptions().seed);
std::vector<Eigen::Vector3d> sampleSurfacePoints(const Reconstruction& views, int pixel_step, unsigned seed = SampleOptions().seed);

}  // namespace parallax
