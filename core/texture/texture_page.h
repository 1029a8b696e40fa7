#pragma once
// One atlas page as a list of what goes on it: each chart's photo, the rectangle copied from it and
// where it lands, the colour offsets at its faces' corners (seam levelling), and the cells of faces
// no photo sees. Texturing lays the pages out from the whole mesh; drawing a page needs only this
// and the photos its charts use, so each page is a task of its own (pipeline/executor.h) and no
// process holds every photo at once.
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "base/progress.h"

namespace parallax {

struct PageChart {
  int photo = 0;                         // index into TexturePage::photos
  int x = 0, y = 0, w = 0, h = 0;        // the rectangle copied from the photo (its pixels)
  int px = 0, py = 0;                    // where the rectangle goes on the page
  std::vector<Eigen::Vector2f> points;   // the chart's vertices, in the photo's pixels
  std::vector<cv::Vec3f> offsets;        // the colour offset (BGR) at each of them
  std::vector<Eigen::Vector3i> faces;    // the chart's faces, as indices into points
};

struct PageCell {  // a face no photo sees: a square of one colour
  int x = 0, y = 0;
  cv::Vec3f colour;
};

struct TexturePage {
  int side = 0;                     // the page is side x side pixels
  int cell = 4;                     // size of a PageCell
  int padding = 2;                  // photo pixels around each chart that the offsets spread into
  bool level_seams = true;          // add the offsets (else the photos' pixels as they are)
  std::vector<std::string> photos;  // names of the photos its charts use
  std::vector<PageChart> charts;
  std::vector<PageCell> cells;
};

// A photo by its name (BGR). Called from several threads at once.
using PhotoSource = std::function<cv::Mat(const std::string& name)>;

// The page's pixels (BGR, side x side; grey where nothing lies). Each photo is read once; its charts
// are drawn in parallel. Throws Error when a photo is missing or smaller than a chart's rectangle.
cv::Mat drawTexturePage(const TexturePage& page, const PhotoSource& photos, const Progress& progress);

// The page as bytes (what a page task reads), and back. Parsing throws Error naming `source` when
// the bytes are cut short, damaged or of another version.
std::string serializeTexturePage(const TexturePage& page);
TexturePage parseTexturePage(const std::string& bytes, const std::string& source);
TexturePage readTexturePage(const std::filesystem::path& path);

}  // namespace parallax
