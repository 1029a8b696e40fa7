// core/io/image_codec against OpenCV's own decoders (imgcodecs, linked into the tests only): the
// same pixels for every layout a photo comes in, orientation applied, bad bytes refused by name.
#include <gtest/gtest.h>

#include <exiv2/exiv2.hpp>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "base/error.h"
#include "io/image_codec.h"
#include "support/test_support.h"

using namespace parallax;
using namespace parallax::test;

namespace {

// A picture with structure in every channel (gradients, a disc, noise).
cv::Mat testPicture(int w, int h) {
  cv::Mat m(h, w, CV_8UC3);
  cv::RNG rng(7);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      m.at<cv::Vec3b>(y, x) = cv::Vec3b(static_cast<uchar>(x * 255 / w), static_cast<uchar>(y * 255 / h),
                                        static_cast<uchar>(rng.uniform(0, 256)));
  cv::circle(m, {w / 2, h / 2}, h / 4, cv::Scalar(30, 200, 90), -1);
  return m;
}

double maxDifference(const cv::Mat& a, const cv::Mat& b) {
  if (a.size() != b.size() || a.type() != b.type()) return 1e9;
  double d = 0;
  cv::minMaxLoc(cv::abs(a - b), nullptr, &d);
  cv::Mat diff;
  cv::absdiff(a, b, diff);
  cv::minMaxLoc(diff.reshape(1), nullptr, &d);
  return d;
}

}  // namespace

TEST(ImageCodec, DecodesWhatOpenCvDecodesInEveryLayout) {
  TempDir dir("codec");
  const cv::Mat bgr = testPicture(97, 61);
  cv::Mat grey, bgra, bgr16, grey16;
  cv::cvtColor(bgr, grey, cv::COLOR_BGR2GRAY);
  cv::cvtColor(bgr, bgra, cv::COLOR_BGR2BGRA);
  bgr.convertTo(bgr16, CV_16U, 257.0);
  grey.convertTo(grey16, CV_16U, 257.0);
  struct Case {
    std::string file;
    cv::Mat image;
    double colour_tolerance, grey_tolerance;  // grey: our weights against OpenCV's per format
  };
  const std::vector<Case> cases = {
      {"c.png", bgr, 0, 1}, {"g.png", grey, 0, 0}, {"a.png", bgra, 0, 1}, {"c16.png", bgr16, 0, 1}, {"g16.png", grey16, 0, 0},
      {"c.jpg", bgr, 0, 0}, {"g.jpg", grey, 0, 0}, {"c.tif", bgr, 0, 1}, {"g.tif", grey, 0, 1}, {"c16.tif", bgr16, 0, 1},
      {"c.ppm", bgr, 0, 1}, {"g.pgm", grey, 0, 0}, {"g16.pgm", grey16, 0, 0},
  };
  for (const auto& c : cases) {
    const fs::path p = dir / c.file;
    ASSERT_TRUE(cv::imwrite(p.string(), c.image)) << c.file;
    const cv::Mat ours = readImage(p, ImageMode::Colour);
    const cv::Mat theirs = cv::imread(p.string(), cv::IMREAD_COLOR);
    EXPECT_EQ(ours.type(), CV_8UC3) << c.file;
    EXPECT_LE(maxDifference(ours, theirs), c.colour_tolerance) << c.file;
    const cv::Mat ours_grey = readImage(p, ImageMode::Grey);
    const cv::Mat theirs_grey = cv::imread(p.string(), cv::IMREAD_GRAYSCALE);
    EXPECT_EQ(ours_grey.type(), CV_8UC1) << c.file;
    EXPECT_LE(maxDifference(ours_grey, theirs_grey), c.grey_tolerance) << c.file;
  }
}

TEST(ImageCodec, WritesWhatOpenCvReadsBack) {
  TempDir dir("codec_write");
  const cv::Mat bgr = testPicture(80, 50);
  cv::Mat grey;
  cv::cvtColor(bgr, grey, cv::COLOR_BGR2GRAY);
  for (const std::string ext : {".png", ".tif"})
    for (const cv::Mat& m : {bgr, grey}) {
      const fs::path p = dir / ("w" + std::to_string(m.channels()) + ext);
      writeImage(p, m);
      EXPECT_EQ(maxDifference(cv::imread(p.string(), cv::IMREAD_UNCHANGED), m), 0) << p;  // lossless
    }
  const fs::path jpg = dir / "w.jpg";
  writeImage(jpg, bgr, 97);
  const cv::Mat back = cv::imread(jpg.string(), cv::IMREAD_COLOR);
  ASSERT_EQ(back.size(), bgr.size());
  // Quality 97 loses what OpenCV's own encoder at 97 loses (the picture's noise channel costs both).
  std::vector<unsigned char> theirs;
  ASSERT_TRUE(cv::imencode(".jpg", bgr, theirs, {cv::IMWRITE_JPEG_QUALITY, 97}));
  const double ours_error = cv::norm(back, bgr, cv::NORM_L1) / bgr.total() / 3;
  const double their_error = cv::norm(cv::imdecode(theirs, cv::IMREAD_COLOR), bgr, cv::NORM_L1) / bgr.total() / 3;
  EXPECT_LE(ours_error, their_error * 1.05 + 0.2) << their_error;
  // The page encoder's bytes decode to the same page.
  const std::vector<unsigned char> png = encodeImage(bgr, ".png");
  EXPECT_EQ(maxDifference(decodeImage(png.data(), png.size(), ImageMode::Colour, "page"), bgr), 0);
  EXPECT_THROW(encodeImage(bgr, ".bmp"), Error);
}

TEST(ImageCodec, ExifOrientationTurnsThePictureUpright) {
  TempDir dir("codec_exif");
  const cv::Mat bgr = testPicture(120, 80);
  const fs::path p = dir / "r.jpg";
  ASSERT_TRUE(cv::imwrite(p.string(), bgr));
  auto image = Exiv2::ImageFactory::open(p.string());
  image->readMetadata();
  Exiv2::ExifData exif;
  exif["Exif.Image.Orientation"] = static_cast<uint16_t>(6);
  image->setExifData(exif);
  image->writeMetadata();
  for (int mode = 0; mode < 2; ++mode) {
    const cv::Mat ours = readImage(p, mode ? ImageMode::Grey : ImageMode::Colour);
    const cv::Mat theirs = cv::imread(p.string(), mode ? cv::IMREAD_GRAYSCALE : cv::IMREAD_COLOR);
    EXPECT_EQ(ours.cols, 80);  // portrait: rotated by 90 degrees
    EXPECT_EQ(ours.rows, 120);
    EXPECT_EQ(maxDifference(ours, theirs), 0);
  }
}

TEST(ImageCodec, DamagedOrForeignBytesAreRefusedWithTheNameGiven) {
  TempDir dir("codec_bad");
  const cv::Mat bgr = testPicture(64, 48);
  for (const std::string ext : {".png", ".jpg", ".tif"}) {
    std::vector<unsigned char> bytes;
    ASSERT_TRUE(cv::imencode(ext, bgr, bytes));
    for (const size_t keep : {size_t(12), bytes.size() / 2}) {
      const std::vector<unsigned char> cut(bytes.begin(), bytes.begin() + static_cast<long>(keep));
      try {
        const cv::Mat m = decodeImage(cut.data(), cut.size(), ImageMode::Colour, "cut" + ext);
        // A JPEG cut in its scan decodes with its lower part grey (libjpeg's warning), as in viewers.
        EXPECT_EQ(ext, ".jpg") << keep;
        EXPECT_EQ(m.size(), bgr.size());
      } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("cut" + ext + ": "), std::string::npos) << e.what();
      }
    }
  }
  // A TIFF in a compression libtiff has no codec for (its tag rewritten): refused, where the reader
  // would have returned a picture of its size made of nothing.
  {
    std::vector<unsigned char> tif;
    ASSERT_TRUE(cv::imencode(".tif", bgr, tif));
    ASSERT_EQ(tif[0], 'I');  // little-endian, as OpenCV writes it
    const auto u16 = [&](size_t at) { return static_cast<unsigned>(tif[at] | (tif[at + 1] << 8)); };
    const size_t ifd = tif[4] | (tif[5] << 8) | (tif[6] << 16) | (static_cast<size_t>(tif[7]) << 24);
    bool patched = false;
    for (unsigned k = 0; k < u16(ifd); ++k) {
      const size_t entry = ifd + 2 + 12 * k;
      if (u16(entry) != 259) continue;  // Compression
      tif[entry + 8] = 10825 & 0xFF;
      tif[entry + 9] = 10825 >> 8;
      patched = true;
    }
    ASSERT_TRUE(patched);
    try {
      decodeImage(tif.data(), tif.size(), ImageMode::Colour, "odd.tif");
      ADD_FAILURE() << "a TIFF in an unknown compression decoded";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("odd.tif: cannot decode TIFF (compression scheme 10825"), std::string::npos) << e.what();
    }
  }
  // An EXIF block whose first directory lies 4 GB away (an offset that wraps 32-bit arithmetic).
  std::vector<unsigned char> jpeg;
  ASSERT_TRUE(cv::imencode(".jpg", bgr, jpeg));
  const unsigned char app1[] = {0xFF, 0xE1, 0x00, 0x10, 'E', 'x', 'i', 'f', 0, 0, 'I', 'I', 42, 0, 0xFF, 0xFF, 0xFF, 0xFF};
  jpeg.insert(jpeg.begin() + 2, std::begin(app1), std::end(app1));
  EXPECT_EQ(jpegExifOrientation(jpeg.data(), jpeg.size()), 1);
  EXPECT_EQ(decodeImage(jpeg.data(), jpeg.size(), ImageMode::Colour, "far.jpg").size(), bgr.size());
  const std::string text = "not a picture at all";
  try {
    decodeImage(reinterpret_cast<const unsigned char*>(text.data()), text.size(), ImageMode::Colour, "notes.png");
    ADD_FAILURE() << "text decoded as a picture";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("notes.png: not a readable image"), std::string::npos) << e.what();
  }
  EXPECT_THROW(readImage(dir / "missing.png", ImageMode::Colour), Error);
}
