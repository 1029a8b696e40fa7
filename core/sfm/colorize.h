#pragma once
// The colours of the sparse points: each point the mean of its observations' pixels (bilinear).
// The photos are read while the mapper runs (it uses one core; the sampling takes another), each
// keypoint's colour kept, so that colouring the finished model reads no photo again.
#include <atomic>
#include <filesystem>
#include <map>
#include <thread>
#include <vector>

#include <Eigen/Core>

#include "scene/reconstruction.h"

namespace parallax {

struct PhotoKeypoints {
  int image_id;
  std::string name;
  const std::vector<Eigen::Vector2d>* points;  // not a copy (8,000 a photo): must outlive the sampler
};

// Colour (RGB, 0..255) at every keypoint of every photo, sampled on a thread of its own from the
// moment it is made. Unreadable photos get no colours, with a warning. The destructor stops the
// sampling and waits for it (a cancelled or failed stage does not wait for the rest).
class KeypointColourSampler {
 public:
  KeypointColourSampler(std::filesystem::path image_dir, std::vector<PhotoKeypoints> photos);
  ~KeypointColourSampler();
  KeypointColourSampler(const KeypointColourSampler&) = delete;
  KeypointColourSampler& operator=(const KeypointColourSampler&) = delete;

  // Waits for the sampling to finish; image id -> one colour per keypoint (absent: unreadable).
  const std::map<int, std::vector<Eigen::Vector3f>>& colours();

 private:
  void sample();

  std::filesystem::path dir_;
  std::vector<PhotoKeypoints> photos_;
  std::map<int, std::vector<Eigen::Vector3f>> colours_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

// Colours each 3D point with the mean of its observations' keypoint colours.
void colorizePoints(Reconstruction& rec, const std::map<int, std::vector<Eigen::Vector3f>>& keypoint_colours);

}  // namespace parallax
