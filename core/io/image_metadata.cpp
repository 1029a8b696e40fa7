#include "io/image_metadata.h"

#include <algorithm>
#include <cctype>
#include <fstream>
#include <vector>

#include <exiv2/exiv2.hpp>

#include "base/error.h"
#include "base/log.h"
#include "io/image_codec.h"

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

enum class ImageFormat { Jpeg, Png, Tiff, Other };

ImageFormat formatOf(const std::vector<unsigned char>& b) {
  if (b.size() >= 3 && b[0] == 0xFF && b[1] == 0xD8 && b[2] == 0xFF) return ImageFormat::Jpeg;
  if (b.size() >= 8 && b[0] == 0x89 && b[1] == 'P' && b[2] == 'N' && b[3] == 'G') return ImageFormat::Png;
  if (b.size() >= 4 && ((b[0] == 'I' && b[1] == 'I' && b[2] == 42 && b[3] == 0) || (b[0] == 'M' && b[1] == 'M' && b[2] == 0 && b[3] == 42)))
    return ImageFormat::Tiff;
  return ImageFormat::Other;
}

long bigEndian(const std::vector<unsigned char>& b, size_t at, int n) {
  long v = 0;
  for (int i = 0; i < n; ++i) v = (v << 8) | b[at + i];
  return v;
}

// The width and height in a JPEG's frame header (SOFn), found by walking the marker segments
// that precede the first scan. {0, 0} when there is none.
std::pair<long, long> jpegFrameSize(const std::vector<unsigned char>& b) {
  size_t i = 2;
  while (i + 1 < b.size()) {
    if (b[i] != 0xFF) return {0, 0};
    while (i < b.size() && b[i] == 0xFF) ++i;  // fill bytes
    if (i >= b.size()) return {0, 0};
    const unsigned char m = b[i++];
    if (m == 0x01 || (m >= 0xD0 && m <= 0xD7)) continue;  // markers without a segment
    if (m == 0xD9 || m == 0xDA || i + 2 > b.size()) return {0, 0};  // end or scan before any frame
    const size_t len = static_cast<size_t>(bigEndian(b, i, 2));
    const bool sof = m >= 0xC0 && m <= 0xCF && m != 0xC4 && m != 0xC8 && m != 0xCC;
    if (sof) {
      if (len < 7 || i + 7 > b.size()) return {0, 0};
      return {bigEndian(b, i + 5, 2), bigEndian(b, i + 3, 2)};
    }
    if (len < 2) return {0, 0};
    i += len;
  }
  return {0, 0};
}

// The size the header declares, read before decoding so that a huge picture is refused by its
// size instead of exhausting memory (the decoders allocate the whole picture first). Only JPEG,
// PNG and TIFF get this far: OpenCV would decode other formats too (PPM, BMP, ...), whose headers
// nothing here checks.
std::pair<long, long> headerSize(const std::vector<unsigned char>& bytes, const fs::path& path) {
  switch (formatOf(bytes)) {
    case ImageFormat::Jpeg: return jpegFrameSize(bytes);
    case ImageFormat::Png:
      if (bytes.size() < 24) return {0, 0};
      return {bigEndian(bytes, 16, 4), bigEndian(bytes, 20, 4)};
    case ImageFormat::Tiff:
      try {
        auto image = Exiv2::ImageFactory::open(bytes.data(), static_cast<long>(bytes.size()));
        if (!image.get()) return {0, 0};
        image->readMetadata();
        return {static_cast<long>(image->pixelWidth()), static_cast<long>(image->pixelHeight())};
      } catch (const std::exception&) {
        return {0, 0};
      }
    case ImageFormat::Other: break;
  }
  throw Error(path.string(), "not a readable image (its contents are not JPEG, PNG or TIFF)");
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
  const auto [w, h] = headerSize(bytes, path);
  if (w <= 0 || h <= 0) throw Error(path.string(), "not a readable image (its header gives no picture size: corrupt or truncated)");
  if (static_cast<double>(w) * static_cast<double>(h) > kMaxImagePixels)
    throw Error(path.string(), "image is " + std::to_string(w) + " x " + std::to_string(h) + " pixels (" +
                                   std::to_string(static_cast<long long>(double(w) * h / 1e6)) + " megapixels); Parallax reads up to " +
                                   std::to_string(static_cast<long long>(kMaxImagePixels / 1e6)) + " megapixels: scale it down first");
  const cv::Mat img = decodeImage(bytes.data(), bytes.size(), ImageMode::Colour, path.string());  // throws, never empty
  if (img.cols < 16 || img.rows < 16) throw Error(path.string(), "image is too small (" + std::to_string(img.cols) + "x" + std::to_string(img.rows) + ")");
  return img;
}

}  // namespace

ImageMetadata readImageMetadata(const fs::path& path, cv::Mat* decoded) {
  const auto bytes = readBytesChecked(path);
  const cv::Mat img = decode(bytes, path);
  ImageMetadata md;
  md.width = img.cols;
  md.height = img.rows;
  readExif(bytes, md, path);
  if (decoded) *decoded = img;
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
