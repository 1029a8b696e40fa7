#include "io/image_metadata.h"

#include <algorithm>
#include <cctype>
#include <fstream>
#include <vector>

#include <exiv2/exiv2.hpp>
#include <opencv2/imgcodecs.hpp>

#include "base/error.h"
#include "base/log.h"

namespace parallax {

namespace fs = std::filesystem;

bool isImageExtension(const fs::path& p) {
  std::string e = p.extension().string();
  std::transform(e.begin(), e.end(), e.begin(), [](unsigned char c) { return std::tolower(c); });
  return e == ".jpg" || e == ".jpeg" || e == ".png" || e == ".tif" || e == ".tiff";
}

namespace {

std::string trim(std::string s) {
  while (!s.empty() && (std::isspace((unsigned char)s.back()) || s.back() == '\0')) s.pop_back();
  size_t i = 0;
  while (i < s.size() && std::isspace((unsigned char)s[i])) ++i;
  return s.substr(i);
}

// Reads the raw bytes and checks the format's own end marker, because decoders quietly return a
// partly grey picture for a truncated JPEG.
std::vector<unsigned char> readBytesChecked(const fs::path& path) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throw Error(path.string(), "file does not exist");
  if (!fs::is_regular_file(path, ec)) throw Error(path.string(), "not a regular file");
  const auto size = fs::file_size(path, ec);
  if (ec) throw Error(path.string(), "cannot read file size");
  if (size == 0) throw Error(path.string(), "file is empty (0 bytes)");
  if (size > (uintmax_t(2) << 30))
    throw Error(path.string(), "file is " + std::to_string(size >> 20) + " MB, larger than any photo Parallax reads (2 GB)");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path.string(), "cannot open for reading (permissions?)");
  std::vector<unsigned char> bytes(size);
  in.read(reinterpret_cast<char*>(bytes.data()), static_cast<std::streamsize>(size));
  if (!in) throw Error(path.string(), "read failed");
  const bool jpeg = size >= 3 && bytes[0] == 0xFF && bytes[1] == 0xD8 && bytes[2] == 0xFF;
  if (jpeg) {
    // The EOI marker (FF D9) must be near the end (some cameras pad a few bytes after it).
    bool eoi = false;
    const size_t window = std::min<size_t>(size, 4096);
    for (size_t i = size - 1; i + window >= size && i >= 1; --i) {
      if (bytes[i - 1] == 0xFF && bytes[i] == 0xD9) { eoi = true; break; }
    }
    if (!eoi) throw Error(path.string(), "JPEG is truncated (no end-of-image marker)");
  }
  return bytes;
}

double rationalValue(const Exiv2::ExifData& exif, const char* key) {
  auto it = exif.findKey(Exiv2::ExifKey(key));
  if (it == exif.end() || it->count() == 0) return 0;
  const Exiv2::Rational r = it->toRational(0);
  if (r.second == 0) return 0;
  return static_cast<double>(r.first) / r.second;
}

long longValue(const Exiv2::ExifData& exif, const char* key) {
  auto it = exif.findKey(Exiv2::ExifKey(key));
  if (it == exif.end() || it->count() == 0) return 0;
  return it->toLong(0);
}

std::string stringValue(const Exiv2::ExifData& exif, const char* key) {
  auto it = exif.findKey(Exiv2::ExifKey(key));
  if (it == exif.end()) return "";
  return trim(it->toString());
}

// Exiv2's own complaints go to our debug log, not to the user's terminal.
void exivLog(int, const char* msg) { logDebug("exiv2: ", msg); }

// The size the header declares, read before decoding so that a huge picture is refused by its
// size instead of exhausting memory. {0, 0} when Exiv2 cannot tell (the decoder then decides).
std::pair<long, long> headerSize(const std::vector<unsigned char>& bytes) {
  try {
    auto image = Exiv2::ImageFactory::open(bytes.data(), static_cast<long>(bytes.size()));
    if (!image.get()) return {0, 0};
    image->readMetadata();
    return {static_cast<long>(image->pixelWidth()), static_cast<long>(image->pixelHeight())};
  } catch (const std::exception&) {
    return {0, 0};
  }
}

void readExif(const std::vector<unsigned char>& bytes, ImageMetadata& md, const fs::path& path) {
  try {
    auto image = Exiv2::ImageFactory::open(bytes.data(), static_cast<long>(bytes.size()));
    if (!image.get()) return;
    image->readMetadata();
    const Exiv2::ExifData& exif = image->exifData();
    if (exif.empty()) return;
    md.make = stringValue(exif, "Exif.Image.Make");
    md.model = stringValue(exif, "Exif.Image.Model");
    md.orientation = static_cast<int>(longValue(exif, "Exif.Image.Orientation"));
    if (md.orientation < 1 || md.orientation > 8) md.orientation = 1;
    md.focal_mm = rationalValue(exif, "Exif.Photo.FocalLength");
    md.focal_35mm = static_cast<double>(longValue(exif, "Exif.Photo.FocalLengthIn35mmFilm"));
    md.focal_plane_x_res = rationalValue(exif, "Exif.Photo.FocalPlaneXResolution");
    const long unit = longValue(exif, "Exif.Photo.FocalPlaneResolutionUnit");
    md.focal_plane_unit_mm = unit == 3 ? 10.0 : unit == 4 ? 1.0 : unit == 2 ? 25.4 : 0.0;
    md.exif_width = static_cast<int>(longValue(exif, "Exif.Photo.PixelXDimension"));
  } catch (const std::exception& e) {
    // Broken EXIF is not fatal: the picture may still be fine.
    logWarn(path.string(), ": the EXIF block is damaged (", e.what(), "); the photo is used without its camera facts");
  }
}

cv::Mat decode(const std::vector<unsigned char>& bytes, const fs::path& path) {
  static const bool quiet = [] {
    Exiv2::LogMsg::setHandler(exivLog);
    return true;
  }();
  (void)quiet;
  const auto [w, h] = headerSize(bytes);
  if (static_cast<double>(w) * static_cast<double>(h) > kMaxImagePixels)
    throw Error(path.string(), "image is " + std::to_string(w) + " x " + std::to_string(h) + " pixels (" +
                                   std::to_string(static_cast<long long>(double(w) * h / 1e6)) + " megapixels); Parallax reads up to " +
                                   std::to_string(static_cast<long long>(kMaxImagePixels / 1e6)) + " megapixels: scale it down first");
  cv::Mat buf(1, static_cast<int>(bytes.size()), CV_8U, const_cast<unsigned char*>(bytes.data()));
  cv::Mat img;
  try {
    img = cv::imdecode(buf, cv::IMREAD_COLOR);
  } catch (const cv::Exception& e) {
    throw Error(path.string(), std::string("cannot decode image (") + e.what() + ")");
  }
  if (img.empty()) throw Error(path.string(), "not a readable image (corrupt, truncated, or not JPEG/PNG/TIFF)");
  if (img.cols < 16 || img.rows < 16) throw Error(path.string(), "image is too small (" + std::to_string(img.cols) + "x" + std::to_string(img.rows) + ")");
  return img;
}

}  // namespace

ImageMetadata readImageMetadata(const fs::path& path) {
  const auto bytes = readBytesChecked(path);
  const cv::Mat img = decode(bytes, path);
  ImageMetadata md;
  md.width = img.cols;
  md.height = img.rows;
  readExif(bytes, md, path);
  return md;
}

cv::Mat loadImageColor(const fs::path& path) {
  const auto bytes = readBytesChecked(path);
  return decode(bytes, path);
}

FocalPrior focalPrior(const ImageMetadata& md) {
  FocalPrior p;
  const double maxdim = std::max(md.width, md.height);
  if (md.focal_35mm > 0) {
    // The 35 mm equivalent refers to the 36 mm long side of the film frame.
    p.focal_px = md.focal_35mm / 36.0 * maxdim;
    p.from_exif = true;
    p.source = "35mm-equivalent";
    return p;
  }
  if (md.focal_mm > 0) {
    const double sw = sensorWidthMM(md.make, md.model);
    if (sw > 0) {
      p.focal_px = md.focal_mm / sw * maxdim;
      p.from_exif = true;
      p.source = "sensor table";
      return p;
    }
    if (md.focal_plane_x_res > 0 && md.focal_plane_unit_mm > 0) {
      const double recorded_width = md.exif_width > 0 ? md.exif_width : maxdim;
      const double sensor_mm = recorded_width / md.focal_plane_x_res * md.focal_plane_unit_mm;
      if (sensor_mm > 1 && sensor_mm < 60) {
        p.focal_px = md.focal_mm / sensor_mm * maxdim;
        p.from_exif = true;
        p.source = "focal plane resolution";
        return p;
      }
    }
  }
  p.focal_px = 1.2 * maxdim;
  p.from_exif = false;
  p.source = "default 1.2*max(w,h)";
  return p;
}

}  // namespace parallax
