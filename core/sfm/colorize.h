#pragma once
// The colours of the sparse points: each point the mean of its observations' pixels (bilinear).
// The features stage keeps every keypoint's colour in the database while it has the photo decoded
// (keypointColours); a photo without them (a database from COLMAP or an older Parallax) is read
// while the mapper runs, on a thread of its own (KeypointColourSampler).
#include <atomic>
#include <filesystem>
#include <map>
#include <thread>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "io/database.h"
#include "scene/reconstruction.h"

namespace parallax {

// The colour of a BGR picture at (x, y), bilinear (invalid without a 2 x 2 neighbourhood).
KeypointColour keypointColour(const cv::Mat& bgr, double x, double y);
std::vector<KeypointColour> keypointColours(const cv::Mat& bgr, const std::vector<Keypoint>& keypoints);

struct PhotoKeypoints {
  int image_id;
  std::string name;
  const std::vector<Eigen::Vector2d>* points;  // not a copy (8,000 a photo): must outlive the sampler
};

// The colour at every keypoint of every photo given, sampled on a thread of its own from the
// moment it is made. Unreadable photos get no colours, with a warning. The destructor stops the
// sampling and waits for it (a cancelled or failed stage does not wait for the rest).
class KeypointColourSampler {
 public:
  KeypointColourSampler(std::filesystem::path image_dir, std::vector<PhotoKeypoints> photos);
  ~KeypointColourSampler();
  KeypointColourSampler(const KeypointColourSampler&) = delete;
  KeypointColourSampler& operator=(const KeypointColourSampler&) = delete;

  // Waits for the sampling to finish; image id -> one colour per keypoint (absent: unreadable).
  std::map<int, std::vector<KeypointColour>> takeColours();

 private:
  void sample();

  std::filesystem::path dir_;
  std::vector<PhotoKeypoints> photos_;
  std::map<int, std::vector<KeypointColour>> colours_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

// Colours each 3D point with the mean of its observations' keypoint colours.
void colorizePoints(Reconstruction& rec, const std::map<int, std::vector<KeypointColour>>& keypoint_colours);

}  // namespace parallax
