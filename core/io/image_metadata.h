#pragma once
// Reading an image file for import: decoded size (after EXIF orientation) and the EXIF facts
// that give a focal length prior.
#include <filesystem>
#include <optional>
#include <string>

#include <opencv2/core.hpp>

namespace parallax {

struct ImageMetadata {
  int width = 0, height = 0;  // after EXIF orientation
  std::string make, model;
  int orientation = 1;        // EXIF orientation tag, 1 = upright
  double focal_mm = 0;        // Exif.Photo.FocalLength
  double focal_35mm = 0;      // Exif.Photo.FocalLengthIn35mmFilm
  double focal_plane_x_res = 0;  // pixels per unit on the sensor
  double focal_plane_unit_mm = 0;
  int exif_width = 0;         // PixelXDimension as recorded (pre-orientation)
};

struct FocalPrior {
  double focal_px = 0;
  bool from_exif = false;
  std::string source;  // "35mm-equivalent", "sensor table", "focal plane resolution", "default 1.2*max(w,h)"
};

// Larger photos are refused by the size their header states, before any decoding (a 200 MP phone
// photo is 3 bytes x 200 M = 600 MB decoded; a 30000 x 30000 PNG would be 2.7 GB).
constexpr double kMaxImagePixels = 250e6;

bool isImageExtension(const std::filesystem::path& p);  // .jpg .jpeg .png .tif .tiff (any case)

// Decodes the file fully (so truncated or corrupt files are caught) and reads EXIF; the decoded
// photo (as loadImageColor gives it) goes to *decoded when asked for. Throws Error naming the file
// and the problem.
ImageMetadata readImageMetadata(const std::filesystem::path& path, cv::Mat* decoded = nullptr);

// Loads the image (colour, EXIF orientation applied). Throws Error on failure.
cv::Mat loadImageColor(const std::filesystem::path& path);

FocalPrior focalPrior(const ImageMetadata& md);

// Sensor width in mm for a camera model, from the built-in table; 0 when unknown.
double sensorWidthMM(const std::string& make, const std::string& model);

}  // namespace parallax
