#pragma once
// Which pixels of a view may get a dense point: those whose ray can meet the region of interest
// (the box's projection), narrowed by the photo's own mask where the user gave one. Pixels left
// out are never matched, so the work goes to the object and not to the room around it.
#include <filesystem>
#include <string>

#include <opencv2/core.hpp>

#include "mvs/dense_view.h"
#include "scene/oriented_box.h"

namespace parallax {

// The box's silhouette in the view (CV_8U, 255 inside, grown by `margin_px`); an empty Mat where
// the box reaches behind the camera (every pixel may see it).
cv::Mat boxSilhouette(const DenseView& view, const OrientedBox& box, int margin_px);

// The object inside a silhouette, cut from its background with OpenCV's grabCut (for a turntable or
// a plain background): outside the silhouette is background for certain, inside it probably the
// object; the colours decide the rest (where the silhouette fills the photo, its rim stands in for
// the background). Worked on the photo shrunk to at most kCutWorkingSize px wide, the answer grown
// by a few pixels (a matching window at the edge still sees the object). Returns the silhouette
// itself where the cut keeps almost nothing of it; *cut says which.
constexpr int kCutWorkingSize = 640;
cv::Mat cutBackground(const cv::Mat& photo_bgr, const cv::Mat& silhouette, bool* cut);

// Narrows [depth_min, depth_max] to the depths the box spans in the view (a little wider, for the
// rounding of its corners). False when the box lies wholly outside the range or the photo.
bool clipDepthRangeToBox(const DenseView& view, const OrientedBox& box, double* depth_min, double* depth_max);

// Where the dense workspace keeps a view's mask (the pixels it may match: the region's silhouette
// and the photo's own mask, 255 = keep), and the mask itself; an empty Mat when the view has none.
std::filesystem::path viewMaskDir(const std::filesystem::path& workspace);
std::filesystem::path viewMaskPath(const std::filesystem::path& workspace, const std::string& view);
cv::Mat readViewMask(const std::filesystem::path& workspace, const std::string& view);

}  // namespace parallax
