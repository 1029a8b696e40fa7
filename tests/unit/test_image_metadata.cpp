#include <gtest/gtest.h>

#include <exiv2/exiv2.hpp>
#include <chrono>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "io/image_metadata.h"
#include "io/photo_handoff.h"
#include "support/test_support.h"

using namespace parallax;
using namespace parallax::test;

namespace {
fs::path writeJpegWithExif(const TempDir& dir, const std::string& name, int orientation, const std::string& model,
                           double focal_mm, int focal35) {
  cv::Mat img(300, 400, CV_8UC3, cv::Scalar(40, 90, 200));
  cv::rectangle(img, {20, 20}, {120, 60}, cv::Scalar(255, 255, 255), -1);
  const fs::path p = dir / name;
  cv::imwrite(p.string(), img);
  auto image = Exiv2::ImageFactory::open(p.string());
  image->readMetadata();
  Exiv2::ExifData& exif = image->exifData();
  exif["Exif.Image.Orientation"] = static_cast<uint16_t>(orientation);
  exif["Exif.Image.Make"] = std::string("Canon");
  exif["Exif.Image.Model"] = model;
  if (focal_mm > 0) exif["Exif.Photo.FocalLength"] = Exiv2::Rational(static_cast<int>(focal_mm * 10), 10);
  if (focal35 > 0) exif["Exif.Photo.FocalLengthIn35mmFilm"] = static_cast<uint16_t>(focal35);
  image->setExifData(exif);
  image->writeMetadata();
  return p;
}
}  // namespace

TEST(ImageMetadata, OrientationFocalPriorsAndFallback) {
  TempDir dir("exif");
  // Orientation 6 (rotate 90 deg): the decoded picture is portrait.
  const auto rotated = readImageMetadata(writeJpegWithExif(dir, "r.jpg", 6, "Canon EOS 5D", 0, 0));
  EXPECT_EQ(rotated.orientation, 6);
  EXPECT_EQ(rotated.width, 300);
  EXPECT_EQ(rotated.height, 400);
  // 35 mm equivalent wins: 36 mm film side = long image side.
  const auto m35 = readImageMetadata(writeJpegWithExif(dir, "a.jpg", 1, "Canon EOS 5D", 24, 36));
  FocalPrior p = focalPrior(m35);
  EXPECT_TRUE(p.from_exif);
  EXPECT_EQ(p.source, "35mm-equivalent");
  EXPECT_NEAR(p.focal_px, 400.0, 1e-9);
  // Focal in mm with a known sensor (EOS 5D: 35.8 mm wide).
  const auto mm = readImageMetadata(writeJpegWithExif(dir, "b.jpg", 1, "Canon EOS 5D", 50, 0));
  p = focalPrior(mm);
  EXPECT_EQ(p.source, "sensor table");
  EXPECT_NEAR(p.focal_px, 50.0 / 35.8 * 400, 1e-6);
  // Unknown camera, no 35 mm value: the 1.2 * max(w, h) guess, flagged as not from EXIF.
  const auto unknown = readImageMetadata(writeJpegWithExif(dir, "c.jpg", 1, "Mystery Cam 3000", 8, 0));
  p = focalPrior(unknown);
  EXPECT_FALSE(p.from_exif);
  EXPECT_NEAR(p.focal_px, 480.0, 1e-9);
  EXPECT_GT(sensorWidthMM("NIKON CORPORATION", "NIKON D800"), 35);
}

TEST(ImageMetadata, BrokenFilesNameTheProblem) {
  TempDir dir("broken");
  std::ofstream(dir / "empty.jpg").close();
  std::ofstream(dir / "text.png") << "hello";
  // A PPM named .jpg: OpenCV would decode it, allocating its declared 2.7 GB before reading a pixel
  // (found by fuzz_image). Only JPEG, PNG and TIFF contents are decoded.
  std::ofstream(dir / "portable.jpg", std::ios::binary) << "P6\n30000 30000\n255\n" << std::string(1000, 'x');
  // A JPEG whose frame header declares 30000 x 20000 pixels: refused by the declared size.
  {
    std::ofstream f(dir / "bigframe.jpg", std::ios::binary);
    const unsigned char head[] = {0xFF, 0xD8, 0xFF, 0xE0, 0x00, 0x04, 0x00, 0x00,  // SOI, a short APP0
                                  0xFF, 0xC0, 0x00, 0x11, 0x08, 0x4E, 0x20, 0x75, 0x30, 0x03};  // SOF0: h 20000, w 30000
    f.write(reinterpret_cast<const char*>(head), sizeof head);
    f << std::string(100, '\0');
    f.put(char(0xFF)).put(char(0xD9));
  }
  // A JPEG with no frame header before its end.
  {
    std::ofstream f(dir / "noframe.jpg", std::ios::binary);
    const unsigned char b[] = {0xFF, 0xD8, 0xFF, 0xFE, 0x00, 0x05, 'a', 'b', 'c', 0xFF, 0xD9};
    f.write(reinterpret_cast<const char*>(b), sizeof b);
  }
  for (const auto& [name, problem] : std::vector<std::pair<std::string, std::string>>{
           {"empty.jpg", "file is empty"},
           {"text.png", "not a readable image"},
           {"missing.jpg", "does not exist"},
           {"portable.jpg", "its contents are not JPEG, PNG or TIFF"},
           {"bigframe.jpg", "image is 30000 x 20000 pixels (600 megapixels)"},
           {"noframe.jpg", "its header gives no picture size"}}) {
    try {
      readImageMetadata(dir / name);
      FAIL() << name;
    } catch (const std::exception& e) {
      EXPECT_NE(std::string(e.what()).find(name), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(problem), std::string::npos) << e.what();
    }
  }
}

// The import's decoded photos handed to features: the same pixels as decoding again, taken once,
// refused when the file changed in between or the budget is spent, and nothing kept while off.
TEST(PhotoHandoff, HandsOverTheSameDecodeOnce) {
  TempDir dir("handoff");
  cv::Mat a(64, 80, CV_8UC3, cv::Scalar(10, 20, 30)), b(64, 80, CV_8UC3, cv::Scalar(200, 100, 50));
  cv::circle(a, {40, 32}, 12, cv::Scalar(250, 250, 250), -1);
  cv::imwrite((dir / "a.png").string(), a);
  cv::imwrite((dir / "b.png").string(), b);
  cv::imwrite((dir / "c.png").string(), b);

  photo_handoff::enable(0);  // off: nothing kept
  cv::Mat decoded;
  readImageMetadata(dir / "a.png", &decoded);
  photo_handoff::put(dir / "a.png", decoded);
  EXPECT_EQ(photo_handoff::bytesHeld(), 0u);

  photo_handoff::enable(2 * 64 * 80 * 3);  // room for two photos
  for (const char* n : {"a.png", "b.png", "c.png"}) {
    readImageMetadata(dir / n, &decoded);
    photo_handoff::put(dir / n, decoded);
  }
  EXPECT_EQ(photo_handoff::bytesHeld(), 2u * 64 * 80 * 3);  // the third did not fit
  const cv::Mat taken = photo_handoff::take(dir / "./a.png");  // the same file, spelt another way
  ASSERT_FALSE(taken.empty());
  EXPECT_EQ(cv::norm(taken, loadImageColor(dir / "a.png"), cv::NORM_INF), 0.0);
  EXPECT_TRUE(photo_handoff::take(dir / "a.png").empty());  // taken once
  EXPECT_TRUE(photo_handoff::take(dir / "c.png").empty());  // never kept
  // b.png rewritten after the import: decoded again, not handed over.
  cv::imwrite((dir / "b.png").string(), a);
  fs::last_write_time(dir / "b.png", fs::last_write_time(dir / "b.png") + std::chrono::seconds(2));
  EXPECT_TRUE(photo_handoff::take(dir / "b.png").empty());
  EXPECT_EQ(photo_handoff::bytesHeld(), 0u);

  readImageMetadata(dir / "c.png", &decoded);
  photo_handoff::put(dir / "c.png", decoded);
  EXPECT_GT(photo_handoff::bytesHeld(), 0u);
  photo_handoff::clear();
  EXPECT_EQ(photo_handoff::bytesHeld(), 0u);
  photo_handoff::enable(0);
}
