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

// Narrows [depth_min, depth_max] to the depths the box spans in the view (a little wider, for the
// rounding of its corners). False when the box lies wholly outside the range or the photo.
bool clipDepthRangeToBox(const DenseView& view, const OrientedBox& box, double* depth_min, double* depth_max);

// Where the dense workspace keeps a view's mask (the pixels it may match: the region's silhouette
// and the photo's own mask, 255 = keep), and the mask itself; an empty Mat when the view has none.
std::filesystem::path viewMaskDir(const std::filesystem::path& workspace);
std::filesystem::path viewMaskPath(const std::filesystem::path& workspace, const std::string& view);
cv::Mat readViewMask(const std::filesystem::path& workspace, const std::string& view);

}  // namespace parallax
