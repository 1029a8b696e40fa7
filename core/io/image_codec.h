#pragma once
// Photos (JPEG, PNG, TIFF; PGM/PPM for stereo ground truth) and the images Parallax writes, through libjpeg-turbo, libpng and
// libtiff directly. OpenCV's imgcodecs does the same with these very libraries, but it links GDAL
// and with it about 120 shared libraries, which every parallax-cli command paid for at start
// (0.15 s of the temple's 2.7 s sparse run, measured).
//
// Decoded pictures are 8-bit: colour as BGR (OpenCV's order), grey as one channel, whatever the
// file holds (16-bit, grey, palette, alpha, CMYK). A JPEG's EXIF orientation is applied, so the
// picture is upright as the photographer saw it (as cv::imread does).
#include <cstddef>
#include <filesystem>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "io/image_metadata.h"  // kMaxImagePixels: a bigger picture is refused by its header

namespace parallax {

enum class ImageMode { Colour, Grey };

// Throws Error naming `name` and the problem (not an image, damaged, too large, ...).
cv::Mat decodeImage(const unsigned char* data, size_t size, ImageMode mode, const std::string& name);
cv::Mat readImage(const std::filesystem::path& path, ImageMode mode);

// 8-bit images of 1 or 3 channels (BGR). The format follows the extension: .png, .jpg/.jpeg
// (quality 0..100), .tif/.tiff. Throws Error on failure; writeImage writes `path` itself (callers
// write to a temporary name and rename).
std::vector<unsigned char> encodeImage(const cv::Mat& image, const std::string& extension, int jpeg_quality = 95);
void writeImage(const std::filesystem::path& path, const cv::Mat& image, int jpeg_quality = 95);

// The orientation (1..8) in a JPEG's EXIF block, 1 when there is none.
int jpegExifOrientation(const unsigned char* data, size_t size);

}  // namespace parallax
