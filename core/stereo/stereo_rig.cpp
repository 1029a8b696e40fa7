#include "stereo/stereo_rig.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>

#include "base/error.h"
#include "io/image_metadata.h"
#include "io/model_io.h"

namespace parallax {

namespace fs = std::filesystem;

std::vector<std::string> listPhotos(const fs::path& dir) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw Error(dir.string(), "is not a folder");
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    if (e.is_regular_file() && isImageExtension(e.path())) names.push_back(e.path().filename().string());
  }
  std::sort(names.begin(), names.end());
  return names;
}

namespace {

void checkSize(const fs::path& photo, const StereoRig& rig) {
  ImageMetadata md;
  try {
    md = readImageMetadata(photo);
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {
    throw Error(photo.string(), std::string("cannot read this photo (") + e.what() + ")");
  }
  if (md.width != rig.width || md.height != rig.height)
    throw Error(photo.string(), "is " + std::to_string(md.width) + "x" + std::to_string(md.height) + " but the sequence's photos are " +
                                    std::to_string(rig.width) + "x" + std::to_string(rig.height) +
                                    " (left and right photos must all have one size: rectified pairs)");
}

}  // namespace

StereoSequence readStereoSequence(const fs::path& left_dir, const fs::path& right_dir, const fs::path& calib, const fs::path& poses) {
  StereoSequence s;
  s.left_dir = fs::absolute(left_dir).lexically_normal();
  s.right_dir = fs::absolute(right_dir).lexically_normal();
  s.rig = readKittiCalib(calib);
  const auto left = listPhotos(left_dir), right = listPhotos(right_dir);
  if (left.size() < 2) throw Error(left_dir.string(), "needs at least 2 left photos (found " + std::to_string(left.size()) + ")");
  if (right.empty()) throw Error(right_dir.string(), "holds no right photos");
  const bool same_names = std::includes(right.begin(), right.end(), left.begin(), left.end());
  if (!same_names) {
    const bool some_names = std::any_of(left.begin(), left.end(), [&](const std::string& n) { return std::binary_search(right.begin(), right.end(), n); });
    if (some_names)
      for (const auto& m : left)
        if (!std::binary_search(right.begin(), right.end(), m))
          throw Error((right_dir / m).string(), "missing: the left photo " + (left_dir / m).string() + " has no right photo");
    if (right.size() != left.size())
      throw Error(right_dir.string(), "holds " + std::to_string(right.size()) + " right photos for " + std::to_string(left.size()) +
                                          " left photos in " + left_dir.string() + " (missing right photos?)");
  }
  const ImageMetadata first = readImageMetadata(left_dir / left[0]);
  s.rig.width = first.width;
  s.rig.height = first.height;
  if (s.rig.width <= 0 || s.rig.height <= 0) throw Error((left_dir / left[0]).string(), "cannot read its size");
  for (size_t i = 0; i < left.size(); ++i) {
    StereoFrame f;
    f.left = left[i];
    f.right = same_names ? left[i] : right[i];
    checkSize(left_dir / f.left, s.rig);
    checkSize(right_dir / f.right, s.rig);
    s.frames.push_back(f);
  }
  if (poses.empty()) return s;
  if (fs::is_directory(poses)) {
    const Reconstruction rec = readColmapText(poses);
    std::map<std::string, const Image*> by_name;
    for (const auto& [id, img] : rec.images)
      if (img.registered) by_name[fs::path(img.name).filename().string()] = &img;
    int matched = 0;
    for (auto& f : s.frames) {
      auto it = by_name.find(f.left);
      if (it == by_name.end()) continue;
      f.has_pose = true;
      f.R = it->second->R();
      f.t = it->second->t;
      ++matched;
    }
    if (matched < 2)
      throw Error(poses.string(), "names " + std::to_string(matched) + " of the " + std::to_string(s.frames.size()) +
                                      " left photos in " + left_dir.string() + " (at least 2 posed frames are needed)");
    s.poses_from = "colmap " + fs::absolute(poses).string();
  } else {
    const auto p = readKittiPoses(poses);
    if (p.size() != s.frames.size())
      throw Error(poses.string(), "has " + std::to_string(p.size()) + " poses for " + std::to_string(s.frames.size()) +
                                      " stereo frames in " + left_dir.string() + " (one pose per frame, in order)");
    for (size_t i = 0; i < p.size(); ++i) {
      s.frames[i].has_pose = true;
      s.frames[i].R = p[i].first;
      s.frames[i].t = p[i].second;
    }
    s.poses_from = "kitti " + fs::absolute(poses).string();
  }
  return s;
}

std::vector<int> chooseKeyframes(const std::vector<StereoFrame>& frames, double min_motion, double min_turn_deg) {
  std::vector<int> keys;
  for (int i = 0; i < static_cast<int>(frames.size()); ++i) {
    if (!frames[i].has_pose) continue;
    if (keys.empty()) {
      keys.push_back(i);
      continue;
    }
    const StereoFrame& last = frames[keys.back()];
    const double moved = (frames[i].centre() - last.centre()).norm();
    const double turned = Eigen::AngleAxisd(frames[i].R * last.R.transpose()).angle() * 180.0 / M_PI;
    if (moved >= min_motion || turned >= min_turn_deg) keys.push_back(i);
  }
  return keys;
}

}  // namespace parallax
