#include "io/image_codec.h"

#include <cctype>
#include <csetjmp>
#include <cstdio>
#include <cstring>
#include <fstream>

#include <jpeglib.h>
#include <png.h>
#include <tiffio.h>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "base/error.h"

namespace parallax {

namespace fs = std::filesystem;

namespace {

std::string lowerExtension(const std::string& ext) {
  std::string e = ext;
  for (char& c : e) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return e;
}

void checkSize(double w, double h, const std::string& name) {
  if (w <= 0 || h <= 0) throw Error(name, "not a readable image (its header gives no picture size: corrupt or truncated)");
  if (w * h > kMaxImagePixels)
    throw Error(name, "image is " + std::to_string(static_cast<long long>(w)) + " x " + std::to_string(static_cast<long long>(h)) +
                          " pixels (" + std::to_string(static_cast<long long>(w * h / 1e6)) + " megapixels); Parallax reads up to " +
                          std::to_string(static_cast<long long>(kMaxImagePixels / 1e6)) + " megapixels: scale it down first");
}

// ---- JPEG (libjpeg-turbo) ----

struct JpegError {
  jpeg_error_mgr mgr;
  jmp_buf jump;
  char message[JMSG_LENGTH_MAX];
};

void jpegFail(j_common_ptr c) {
  auto* e = reinterpret_cast<JpegError*>(c->err);
  (*c->err->format_message)(c, e->message);
  std::longjmp(e->jump, 1);
}
void jpegQuiet(j_common_ptr, int) {}  // warnings (a few bad bytes) are not fatal, as in every viewer

// Decodes into *out (through pointers: nothing local to this frame with a destructor lives between
// setjmp and longjmp). A CMYK picture comes out as its four inks. Returns "" or what went wrong;
// a picture over kMaxImagePixels is left undecoded with its size in *w, *h.
std::string decodeJpegInto(const unsigned char* data, size_t size, ImageMode mode, cv::Mat* out, bool* cmyk, double* w,
                           double* h) {
  jpeg_decompress_struct cinfo;
  JpegError err;
  cinfo.err = jpeg_std_error(&err.mgr);
  err.mgr.error_exit = jpegFail;
  err.mgr.emit_message = jpegQuiet;
  if (setjmp(err.jump)) {
    jpeg_destroy_decompress(&cinfo);
    return err.message;
  }
  jpeg_create_decompress(&cinfo);
  jpeg_mem_src(&cinfo, data, static_cast<unsigned long>(size));
  jpeg_read_header(&cinfo, TRUE);
  *w = cinfo.image_width;
  *h = cinfo.image_height;
  if (*w * *h > kMaxImagePixels) {
    jpeg_destroy_decompress(&cinfo);
    return "";
  }
  *cmyk = cinfo.jpeg_color_space == JCS_CMYK || cinfo.jpeg_color_space == JCS_YCCK;
  cinfo.out_color_space = *cmyk ? JCS_CMYK : mode == ImageMode::Grey ? JCS_GRAYSCALE : JCS_EXT_BGR;
  jpeg_start_decompress(&cinfo);
  out->create(static_cast<int>(cinfo.output_height), static_cast<int>(cinfo.output_width),
              CV_8UC(static_cast<int>(cinfo.output_components)));
  while (cinfo.output_scanline < cinfo.output_height) {
    JSAMPROW row = out->ptr<uint8_t>(static_cast<int>(cinfo.output_scanline));
    jpeg_read_scanlines(&cinfo, &row, 1);
  }
  jpeg_finish_decompress(&cinfo);
  jpeg_destroy_decompress(&cinfo);
  return "";
}

cv::Mat decodeJpeg(const unsigned char* data, size_t size, ImageMode mode, const std::string& name) {
  cv::Mat out;
  bool cmyk = false;
  double w = 0, h = 0;
  const std::string why = decodeJpegInto(data, size, mode, &out, &cmyk, &w, &h);
  if (!why.empty()) throw Error(name, "cannot decode JPEG (" + why + ")");
  if (out.empty()) checkSize(w, h, name);
  if (!cmyk) return out;
  // Adobe's CMYK JPEGs store the inks inverted: with c' = 255 - C etc., R = c' k' / 255.
  cv::Mat bgr(out.rows, out.cols, CV_8UC3);
  for (int y = 0; y < out.rows; ++y) {
    const uint8_t* s = out.ptr<uint8_t>(y);
    uint8_t* d = bgr.ptr<uint8_t>(y);
    for (int x = 0; x < out.cols; ++x, s += 4, d += 3) {
      const int k = s[3];
      d[0] = static_cast<uint8_t>(s[2] * k / 255);
      d[1] = static_cast<uint8_t>(s[1] * k / 255);
      d[2] = static_cast<uint8_t>(s[0] * k / 255);
    }
  }
  if (mode == ImageMode::Colour) return bgr;
  cv::Mat grey;
  cv::transform(bgr, grey, cv::Matx13f(0.114f, 0.587f, 0.299f));
  return grey;
}

// ---- PNG (libpng) ----

struct PngSource {
  const unsigned char* data;
  size_t size, at;
};

void pngRead(png_structp png, png_bytep out, png_size_t n) {
  auto* s = static_cast<PngSource*>(png_get_io_ptr(png));
  if (s->at + n > s->size) png_error(png, "the file ends inside the picture (truncated)");
  std::memcpy(out, s->data + s->at, n);
  s->at += n;
}

struct PngFailure {
  std::string message;
};
void pngFail(png_structp png, png_const_charp msg) {
  static_cast<PngFailure*>(png_get_error_ptr(png))->message = msg;
  png_longjmp(png, 1);
}
void pngQuiet(png_structp, png_const_charp) {}

std::string decodePngInto(const unsigned char* data, size_t size, ImageMode mode, cv::Mat* out, std::vector<png_bytep>* rows,
                          bool* too_large, png_uint_32* width, png_uint_32* height) {
  PngFailure failure;
  png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, &failure, pngFail, pngQuiet);
  if (!png) return "out of memory";
  png_infop info = png_create_info_struct(png);
  if (!info) {
    png_destroy_read_struct(&png, nullptr, nullptr);
    return "out of memory";
  }
  PngSource src{data, size, 0};
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_read_struct(&png, &info, nullptr);
    return failure.message.empty() ? "damaged" : failure.message;
  }
  png_set_read_fn(png, &src, pngRead);
  png_set_user_limits(png, 0x7fffffff, 0x7fffffff);
  png_read_info(png, info);
  int depth = 0, type = 0;
  png_get_IHDR(png, info, width, height, &depth, &type, nullptr, nullptr, nullptr);
  if (static_cast<double>(*width) * *height > kMaxImagePixels) {
    *too_large = true;
    png_destroy_read_struct(&png, &info, nullptr);
    return "";
  }
  // Everything to 8 bits per channel, without alpha, in the channel order asked for.
  if (depth == 16) png_set_strip_16(png);
  if (type == PNG_COLOR_TYPE_PALETTE) png_set_palette_to_rgb(png);
  if ((type & PNG_COLOR_MASK_COLOR) == 0 && depth < 8) png_set_expand_gray_1_2_4_to_8(png);
  if (png_get_valid(png, info, PNG_INFO_tRNS)) png_set_tRNS_to_alpha(png);
  png_set_strip_alpha(png);
  const bool colour_file = (type & PNG_COLOR_MASK_COLOR) != 0 || type == PNG_COLOR_TYPE_PALETTE;
  if (mode == ImageMode::Colour) {
    if (!colour_file) png_set_gray_to_rgb(png);
    png_set_bgr(png);
  } else if (colour_file) {
    png_set_rgb_to_gray_fixed(png, 1, 29900, 58700);  // 0.299 R + 0.587 G + 0.114 B, as OpenCV
  }
  png_set_interlace_handling(png);
  png_read_update_info(png, info);
  out->create(static_cast<int>(*height), static_cast<int>(*width), mode == ImageMode::Colour ? CV_8UC3 : CV_8UC1);
  rows->resize(*height);
  for (png_uint_32 y = 0; y < *height; ++y) (*rows)[y] = out->ptr<uint8_t>(static_cast<int>(y));
  png_read_image(png, rows->data());
  png_read_end(png, nullptr);
  png_destroy_read_struct(&png, &info, nullptr);
  return "";
}

cv::Mat decodePng(const unsigned char* data, size_t size, ImageMode mode, const std::string& name) {
  cv::Mat out;
  bool too_large = false;
  png_uint_32 w = 0, h = 0;
  std::vector<png_bytep> rows;
  const std::string why = decodePngInto(data, size, mode, &out, &rows, &too_large, &w, &h);
  if (too_large) checkSize(w, h, name);
  if (!why.empty()) throw Error(name, "cannot decode PNG (" + why + ")");
  return out;
}

// ---- TIFF (libtiff, from memory) ----

struct TiffSource {
  const unsigned char* data;
  toff_t size, at;
};
tsize_t tiffRead(thandle_t h, tdata_t buf, tsize_t n) {
  auto* s = static_cast<TiffSource*>(h);
  const toff_t left = s->at < s->size ? s->size - s->at : 0;
  const toff_t k = std::min<toff_t>(left, static_cast<toff_t>(n));
  std::memcpy(buf, s->data + s->at, k);
  s->at += k;
  return static_cast<tsize_t>(k);
}
tsize_t tiffWriteNone(thandle_t, tdata_t, tsize_t) { return 0; }
toff_t tiffSeek(thandle_t h, toff_t off, int whence) {
  auto* s = static_cast<TiffSource*>(h);
  const toff_t base = whence == SEEK_CUR ? s->at : whence == SEEK_END ? s->size : 0;
  s->at = base + off;
  return s->at;
}
int tiffClose(thandle_t) { return 0; }
toff_t tiffSize(thandle_t h) { return static_cast<TiffSource*>(h)->size; }
int tiffMap(thandle_t, tdata_t*, toff_t*) { return 0; }
void tiffUnmap(thandle_t, tdata_t, toff_t) {}

cv::Mat decodeTiff(const unsigned char* data, size_t size, ImageMode mode, const std::string& name) {
  TIFFSetErrorHandler(nullptr);
  TIFFSetWarningHandler(nullptr);
  TiffSource src{data, static_cast<toff_t>(size), 0};
  TIFF* tif = TIFFClientOpen(name.c_str(), "rm", &src, tiffRead, tiffWriteNone, tiffSeek, tiffClose, tiffSize, tiffMap, tiffUnmap);
  if (!tif) throw Error(name, "cannot decode TIFF (not a readable TIFF file)");
  uint32_t w = 0, h = 0;
  TIFFGetField(tif, TIFFTAG_IMAGEWIDTH, &w);
  TIFFGetField(tif, TIFFTAG_IMAGELENGTH, &h);
  try {
    checkSize(w, h, name);
    uint16_t compression = COMPRESSION_NONE, bits = 8, channels = 1;
    TIFFGetFieldDefaulted(tif, TIFFTAG_COMPRESSION, &compression);
    TIFFGetFieldDefaulted(tif, TIFFTAG_BITSPERSAMPLE, &bits);
    TIFFGetFieldDefaulted(tif, TIFFTAG_SAMPLESPERPIXEL, &channels);
    // A compression this libtiff cannot decode: its reader would return the picture's size in
    // nothing (a damaged 174-byte header with compression 10825 became a 5896 x 39428 photo).
    if (!TIFFIsCODECConfigured(compression))
      throw Error(name, "cannot decode TIFF (compression scheme " + std::to_string(compression) + " is not one Parallax reads)");
    // Each strip (or tile) has an offset and a byte count of at least two bytes each in the file.
    const uint32_t striles = TIFFIsTiled(tif) ? TIFFNumberOfTiles(tif) : TIFFNumberOfStrips(tif);
    if (static_cast<uint64_t>(striles) * 4 > size)
      throw Error(name, "cannot decode TIFF (damaged: its header names more strips than the file holds)");
    // Uncompressed pixels cannot take fewer bytes than the picture needs: a damaged header's size
    // would otherwise have the reader fill hundreds of megapixels from nothing.
    if (compression == COMPRESSION_NONE) {
      uint64_t stored = 0;
      for (uint32_t k = 0; k < striles; ++k) stored += TIFFGetStrileByteCount(tif, k);
      if (static_cast<double>(stored) * 8 < static_cast<double>(w) * h * bits * channels)
        throw Error(name, "cannot decode TIFF (damaged: it holds fewer pixels than its size says)");
    }
  } catch (...) {
    TIFFClose(tif);
    throw;
  }
  // libtiff's RGBA reader handles every layout (8/16 bits, grey, palette, CMYK, planar, tiles).
  cv::Mat rgba(static_cast<int>(h), static_cast<int>(w), CV_8UC4);
  // Stopping at the first damaged strip: a photo read in part would be matched as if whole.
  const int ok = TIFFReadRGBAImageOriented(tif, w, h, reinterpret_cast<uint32_t*>(rgba.data), ORIENTATION_TOPLEFT, 1);
  TIFFClose(tif);
  if (!ok) throw Error(name, "cannot decode TIFF (an unsupported layout, or damaged)");
  cv::Mat out(rgba.rows, rgba.cols, mode == ImageMode::Colour ? CV_8UC3 : CV_8UC1);
  for (int y = 0; y < rgba.rows; ++y) {
    const uint8_t* s = rgba.ptr<uint8_t>(y);  // R, G, B, A in memory (TIFFGetR is the low byte)
    uint8_t* d = out.ptr<uint8_t>(y);
    for (int x = 0; x < rgba.cols; ++x, s += 4) {
      if (mode == ImageMode::Colour) {
        d[3 * x] = s[2];
        d[3 * x + 1] = s[1];
        d[3 * x + 2] = s[0];
      } else {
        d[x] = static_cast<uint8_t>((299 * s[0] + 587 * s[1] + 114 * s[2] + 500) / 1000);
      }
    }
  }
  return out;
}

// ---- PNM (PGM and PPM, binary and text: stereo benchmarks' ground truth) ----

cv::Mat decodePnm(const unsigned char* data, size_t size, ImageMode mode, const std::string& name) {
  const char kind = static_cast<char>(data[1]);
  const bool text = kind == '2' || kind == '3', colour_file = kind == '3' || kind == '6';
  size_t at = 2;
  auto skip = [&] {
    while (at < size && (std::isspace(data[at]) || data[at] == '#')) {
      if (data[at] == '#')
        while (at < size && data[at] != '\n') ++at;
      else
        ++at;
    }
  };
  auto number = [&]() -> long {
    skip();
    long v = 0;
    int digits = 0;
    while (at < size && std::isdigit(data[at]) && digits < 10) v = v * 10 + (data[at++] - '0'), ++digits;
    return digits ? v : -1;
  };
  const long w = number(), h = number(), maxval = number();
  if (w <= 0 || h <= 0 || maxval <= 0 || maxval > 65535) throw Error(name, "not a readable image (a damaged PNM header)");
  checkSize(static_cast<double>(w), static_cast<double>(h), name);
  if (!text) ++at;  // the one whitespace byte before the pixels
  const int channels = colour_file ? 3 : 1, bytes = maxval > 255 ? 2 : 1;
  const size_t count = static_cast<size_t>(w) * static_cast<size_t>(h) * channels;
  if (!text && (at > size || size - at < count * bytes)) throw Error(name, "cannot decode PNM (the file ends inside the picture)");
  cv::Mat raw(static_cast<int>(h), static_cast<int>(w), CV_8UC(channels));
  uint8_t* out = raw.ptr<uint8_t>();
  for (size_t i = 0; i < count; ++i) {
    long v;
    if (text) {
      v = number();
      if (v < 0) throw Error(name, "cannot decode PNM (the file ends inside the picture)");
    } else {
      v = bytes == 2 ? (long(data[at]) << 8) | data[at + 1] : data[at];
      at += bytes;
    }
    out[i] = static_cast<uint8_t>(std::min<long>(bytes == 2 ? v >> 8 : v, 255));  // 16 bits to 8, as OpenCV
  }
  if (colour_file) cv::cvtColor(raw, raw, cv::COLOR_RGB2BGR);
  if (mode == ImageMode::Colour && !colour_file) cv::cvtColor(raw, raw, cv::COLOR_GRAY2BGR);
  if (mode == ImageMode::Grey && colour_file) cv::cvtColor(raw, raw, cv::COLOR_BGR2GRAY);
  return raw;
}

// ---- EXIF orientation ----

uint32_t readUint(const unsigned char* p, int n, bool little) {
  uint32_t v = 0;
  for (int i = 0; i < n; ++i) v |= static_cast<uint32_t>(p[little ? i : n - 1 - i]) << (8 * i);
  return v;
}

// Orientation from a TIFF-structured EXIF block (the APP1 payload after "Exif\0\0").
int tiffOrientation(const unsigned char* t, size_t n) {
  if (n < 8) return 1;
  const bool little = t[0] == 'I' && t[1] == 'I';
  if (!little && !(t[0] == 'M' && t[1] == 'M')) return 1;
  const size_t ifd = readUint(t + 4, 4, little);  // size_t: an offset near 4 G must not wrap around
  if (ifd + 2 > n) return 1;
  const uint32_t count = readUint(t + ifd, 2, little);
  for (uint32_t i = 0; i < count; ++i) {
    const size_t e = ifd + 2 + 12 * static_cast<size_t>(i);
    if (e + 12 > n) return 1;
    if (readUint(t + e, 2, little) == 0x0112) {
      const uint32_t v = readUint(t + e + 8, 2, little);
      return v >= 1 && v <= 8 ? static_cast<int>(v) : 1;
    }
  }
  return 1;
}

// As cv::imread turns a picture upright from its EXIF orientation.
cv::Mat applyOrientation(cv::Mat m, int orientation) {
  cv::Mat t;
  switch (orientation) {
    case 2: cv::flip(m, t, 1); return t;
    case 3: cv::flip(m, t, -1); return t;
    case 4: cv::flip(m, t, 0); return t;
    case 5: cv::transpose(m, t); return t;
    case 6: cv::transpose(m, t); cv::flip(t, t, 1); return t;
    case 7: cv::transpose(m, t); cv::flip(t, t, -1); return t;
    case 8: cv::transpose(m, t); cv::flip(t, t, 0); return t;
    default: return m;
  }
}

// ---- encoders ----

void pngWrite(png_structp png, png_bytep data, png_size_t n) {
  auto* out = static_cast<std::vector<unsigned char>*>(png_get_io_ptr(png));
  out->insert(out->end(), data, data + n);
}
void pngFlush(png_structp) {}

std::string encodePngInto(const cv::Mat& image, std::vector<unsigned char>* out) {
  PngFailure failure;
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, &failure, pngFail, pngQuiet);
  if (!png) return "out of memory";
  png_infop info = png_create_info_struct(png);
  if (!info) {
    png_destroy_write_struct(&png, nullptr);
    return "out of memory";
  }
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    return failure.message.empty() ? "failed" : failure.message;
  }
  png_set_write_fn(png, out, pngWrite, pngFlush);
  // Fast deflate with run-length matching: texture pages and depth pictures are large, and
  // their size barely changes with a higher level.
  png_set_compression_level(png, 1);
  png_set_compression_strategy(png, 3 /* Z_RLE */);
  png_set_IHDR(png, info, static_cast<png_uint_32>(image.cols), static_cast<png_uint_32>(image.rows), 8,
               image.channels() == 3 ? PNG_COLOR_TYPE_RGB : PNG_COLOR_TYPE_GRAY, PNG_INTERLACE_NONE,
               PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_write_info(png, info);
  if (image.channels() == 3) png_set_bgr(png);
  for (int y = 0; y < image.rows; ++y) png_write_row(png, const_cast<png_bytep>(image.ptr<uint8_t>(y)));
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  return "";
}

std::string encodeJpegInto(const cv::Mat& image, int quality, std::vector<unsigned char>* out) {
  jpeg_compress_struct cinfo;
  JpegError err;
  cinfo.err = jpeg_std_error(&err.mgr);
  err.mgr.error_exit = jpegFail;
  unsigned char* buffer = nullptr;
  unsigned long size = 0;
  if (setjmp(err.jump)) {
    jpeg_destroy_compress(&cinfo);
    std::free(buffer);
    return err.message;
  }
  jpeg_create_compress(&cinfo);
  jpeg_mem_dest(&cinfo, &buffer, &size);
  cinfo.image_width = static_cast<JDIMENSION>(image.cols);
  cinfo.image_height = static_cast<JDIMENSION>(image.rows);
  cinfo.input_components = image.channels();
  cinfo.in_color_space = image.channels() == 3 ? JCS_EXT_BGR : JCS_GRAYSCALE;
  jpeg_set_defaults(&cinfo);
  jpeg_set_quality(&cinfo, std::clamp(quality, 0, 100), TRUE);
  jpeg_start_compress(&cinfo, TRUE);
  while (cinfo.next_scanline < cinfo.image_height) {
    JSAMPROW row = const_cast<JSAMPROW>(image.ptr<uint8_t>(static_cast<int>(cinfo.next_scanline)));
    jpeg_write_scanlines(&cinfo, &row, 1);
  }
  jpeg_finish_compress(&cinfo);
  out->assign(buffer, buffer + size);
  jpeg_destroy_compress(&cinfo);
  std::free(buffer);
  return "";
}

// TIFF is written straight to its file (libtiff writes through file descriptors).
void writeTiff(const fs::path& path, const cv::Mat& image) {
  TIFFSetErrorHandler(nullptr);
  TIFFSetWarningHandler(nullptr);
  TIFF* tif = TIFFOpen(path.c_str(), "w");
  if (!tif) throw Error(path.string(), "cannot create the TIFF file");
  const int c = image.channels();
  TIFFSetField(tif, TIFFTAG_IMAGEWIDTH, static_cast<uint32_t>(image.cols));
  TIFFSetField(tif, TIFFTAG_IMAGELENGTH, static_cast<uint32_t>(image.rows));
  TIFFSetField(tif, TIFFTAG_SAMPLESPERPIXEL, c);
  TIFFSetField(tif, TIFFTAG_BITSPERSAMPLE, 8);
  TIFFSetField(tif, TIFFTAG_PHOTOMETRIC, c == 3 ? PHOTOMETRIC_RGB : PHOTOMETRIC_MINISBLACK);
  TIFFSetField(tif, TIFFTAG_PLANARCONFIG, PLANARCONFIG_CONTIG);
  TIFFSetField(tif, TIFFTAG_COMPRESSION, COMPRESSION_LZW);
  TIFFSetField(tif, TIFFTAG_ROWSPERSTRIP, TIFFDefaultStripSize(tif, 0));
  std::vector<uint8_t> row(static_cast<size_t>(image.cols) * c);
  bool ok = true;
  for (int y = 0; y < image.rows && ok; ++y) {
    const uint8_t* s = image.ptr<uint8_t>(y);
    for (int x = 0; x < image.cols; ++x)
      for (int k = 0; k < c; ++k) row[x * c + k] = s[x * c + (c == 3 ? 2 - k : k)];  // BGR -> RGB
    ok = TIFFWriteScanline(tif, row.data(), static_cast<uint32_t>(y), 0) == 1;
  }
  TIFFClose(tif);
  if (!ok) throw Error(path.string(), "cannot write the TIFF file (disk full?)");
}

}  // namespace

int jpegExifOrientation(const unsigned char* b, size_t n) {
  if (n < 4 || b[0] != 0xFF || b[1] != 0xD8) return 1;
  size_t i = 2;
  while (i + 4 <= n && b[i] == 0xFF) {
    const unsigned char m = b[i + 1];
    if (m == 0xDA || m == 0xD9) break;  // the scan starts: no more metadata
    const size_t len = (static_cast<size_t>(b[i + 2]) << 8) | b[i + 3];
    if (len < 2 || i + 2 + len > n) break;
    if (m == 0xE1 && len >= 8 && std::memcmp(b + i + 4, "Exif\0\0", 6) == 0) return tiffOrientation(b + i + 10, len - 8);
    i += 2 + len;
  }
  return 1;
}

cv::Mat decodeImage(const unsigned char* data, size_t size, ImageMode mode, const std::string& name) {
  if (size >= 3 && data[0] == 0xFF && data[1] == 0xD8 && data[2] == 0xFF)
    return applyOrientation(decodeJpeg(data, size, mode, name), jpegExifOrientation(data, size));
  if (size >= 8 && std::memcmp(data, "\x89PNG\r\n\x1a\n", 8) == 0) return decodePng(data, size, mode, name);
  if (size >= 4 && (std::memcmp(data, "II*\0", 4) == 0 || std::memcmp(data, "MM\0*", 4) == 0)) return decodeTiff(data, size, mode, name);
  if (size >= 3 && data[0] == 'P' && std::strchr("2356", data[1]) && data[1] && std::isspace(data[2])) return decodePnm(data, size, mode, name);
  throw Error(name, "not a readable image (not JPEG, PNG, TIFF or PNM)");
}

cv::Mat readImage(const fs::path& path, ImageMode mode) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path.string(), "cannot open the image (missing, or no permission)");
  const std::vector<unsigned char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (bytes.empty()) throw Error(path.string(), "the image file is empty");
  return decodeImage(bytes.data(), bytes.size(), mode, path.string());
}

std::vector<unsigned char> encodeImage(const cv::Mat& image, const std::string& extension, int jpeg_quality) {
  if (image.empty() || image.depth() != CV_8U || (image.channels() != 1 && image.channels() != 3))
    throw Error("image encoding", "only 8-bit pictures of 1 or 3 channels are written");
  const std::string ext = lowerExtension(extension);
  std::vector<unsigned char> out;
  std::string why;
  if (ext == ".png") why = encodePngInto(image, &out);
  else if (ext == ".jpg" || ext == ".jpeg") why = encodeJpegInto(image, jpeg_quality, &out);
  else throw Error("image encoding", "no encoder for '" + extension + "' (png, jpg)");
  if (!why.empty()) throw Error("image encoding", why);
  return out;
}

void writeImage(const fs::path& path, const cv::Mat& image, int jpeg_quality) {
  const std::string ext = lowerExtension(path.extension().string());
  if (ext == ".tif" || ext == ".tiff") {
    if (image.empty() || image.depth() != CV_8U || (image.channels() != 1 && image.channels() != 3))
      throw Error(path.string(), "only 8-bit pictures of 1 or 3 channels are written");
    writeTiff(path, image);
    return;
  }
  const std::vector<unsigned char> bytes = encodeImage(image, ext, jpeg_quality);
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  out.close();
  if (!out) throw Error(path.string(), "cannot write the image (disk full, or no permission?)");
}

}  // namespace parallax
