#include "texture/texture_page.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "base/atomic_file.h"
#include "base/error.h"
#include "base/thread_pool.h"

namespace parallax {

namespace {

// One chart: its rectangle copied from the photo, then the corner offsets interpolated over its faces
// and spread `padding` + 1 pixels beyond them, into the margin that filtering reads.
void drawChart(const PageChart& c, const cv::Mat& photo, int padding, bool level_seams, cv::Mat& page) {
  cv::Mat dst = page(cv::Rect(c.px, c.py, c.w, c.h));
  photo(cv::Rect(c.x, c.y, c.w, c.h)).copyTo(dst);
  if (!level_seams) return;
  cv::Mat off(c.h, c.w, CV_32FC3, cv::Scalar(0, 0, 0));
  cv::Mat mask(c.h, c.w, CV_8U, cv::Scalar(0));
  for (const Eigen::Vector3i& t : c.faces) {
    Eigen::Vector2d a[3];
    for (int k = 0; k < 3; ++k) a[k] = (c.points[t[k]] - Eigen::Vector2f(float(c.x), float(c.y))).cast<double>();
    const int x0 = std::max(0, int(std::floor(std::min({a[0].x(), a[1].x(), a[2].x()}))));
    const int x1 = std::min(c.w - 1, int(std::ceil(std::max({a[0].x(), a[1].x(), a[2].x()}))));
    const int y0 = std::max(0, int(std::floor(std::min({a[0].y(), a[1].y(), a[2].y()}))));
    const int y1 = std::min(c.h - 1, int(std::ceil(std::max({a[0].y(), a[1].y(), a[2].y()}))));
    const double d = (a[1].y() - a[2].y()) * (a[0].x() - a[2].x()) + (a[2].x() - a[1].x()) * (a[0].y() - a[2].y());
    if (std::abs(d) < 1e-12) continue;
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) {
        const double w0 = ((a[1].y() - a[2].y()) * (x - a[2].x()) + (a[2].x() - a[1].x()) * (y - a[2].y())) / d;
        const double w1 = ((a[2].y() - a[0].y()) * (x - a[2].x()) + (a[0].x() - a[2].x()) * (y - a[2].y())) / d;
        const double w2 = 1 - w0 - w1;
        if (w0 < -0.1 || w1 < -0.1 || w2 < -0.1) continue;
        off.at<cv::Vec3f>(y, x) = c.offsets[t[0]] * float(w0) + c.offsets[t[1]] * float(w1) + c.offsets[t[2]] * float(w2);
        mask.at<uint8_t>(y, x) = 255;
      }
  }
  for (int grow = 0; grow < padding + 1; ++grow) {
    cv::Mat next_mask = mask.clone();
    for (int y = 0; y < c.h; ++y)
      for (int x = 0; x < c.w; ++x) {
        if (mask.at<uint8_t>(y, x)) continue;
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx) {
            const int yy = y + dy, xx = x + dx;
            if (yy < 0 || xx < 0 || yy >= c.h || xx >= c.w || !mask.at<uint8_t>(yy, xx) || next_mask.at<uint8_t>(y, x)) continue;
            off.at<cv::Vec3f>(y, x) = off.at<cv::Vec3f>(yy, xx);
            next_mask.at<uint8_t>(y, x) = 255;
          }
      }
    mask = next_mask;
  }
  for (int y = 0; y < c.h; ++y)
    for (int x = 0; x < c.w; ++x) {
      cv::Vec3b& px = dst.at<cv::Vec3b>(y, x);
      const cv::Vec3f& d = off.at<cv::Vec3f>(y, x);
      for (int k = 0; k < 3; ++k) px[k] = cv::saturate_cast<uint8_t>(px[k] + d[k]);
    }
}

// Bytes in and out, host order (a page file is read by the same program on the same cluster).
class Writer {
 public:
  template <typename T>
  void put(const T& v) {
    out_.append(reinterpret_cast<const char*>(&v), sizeof v);
  }
  void putBytes(const void* p, size_t n) {
    if (n > 0) out_.append(static_cast<const char*>(p), n);  // p may be null when n is 0
  }
  void reserve(size_t n) { out_.reserve(n); }
  std::string take() { return std::move(out_); }

 private:
  std::string out_;
};

class Reader {
 public:
  Reader(const std::string& bytes, const std::string& source) : bytes_(bytes), source_(source) {}
  template <typename T>
  T get() {
    T v;
    getBytes(&v, sizeof v);
    return v;
  }
  void getBytes(void* p, size_t n) {
    if (n == 0) return;  // p may be null (an empty list)
    if (n > bytes_.size() - at_) fail("is cut short");
    std::memcpy(p, bytes_.data() + at_, n);
    at_ += n;
  }
  // A count of items of `size` bytes each that must still fit in what is left.
  size_t count(size_t size) {
    const uint32_t n = get<uint32_t>();
    if (size > 0 && n > (bytes_.size() - at_) / size) fail("is cut short (a count larger than the file)");
    return n;
  }
  bool atEnd() const { return at_ == bytes_.size(); }
  [[noreturn]] void fail(const std::string& why) const { throw Error(source_, "this texture page plan " + why + " (run texture again)"); }

 private:
  const std::string& bytes_;
  const std::string& source_;
  size_t at_ = 0;
};

const char kMagic[8] = {'P', 'X', 'P', 'A', 'G', 'E', '1', '\n'};

}  // namespace

cv::Mat drawTexturePage(const TexturePage& page, const PhotoSource& photos, const Progress& progress) {
  cv::Mat out(page.side, page.side, CV_8UC3, cv::Scalar(128, 128, 128));
  // Charts by photo: each photo read once, by one worker, which draws all its charts (the charts'
  // places on the page never overlap).
  std::vector<std::vector<size_t>> by_photo(page.photos.size());
  for (size_t c = 0; c < page.charts.size(); ++c) by_photo[size_t(page.charts[c].photo)].push_back(c);
  ThreadPool::global().parallelFor(by_photo.size(), [&](size_t p) {
    if (by_photo[p].empty()) return;
    progress.check();
    const cv::Mat photo = photos(page.photos[p]);
    if (photo.empty() || photo.type() != CV_8UC3) throw Error(page.photos[p], "cannot read this photo for the texture");
    for (size_t c : by_photo[p]) {
      const PageChart& chart = page.charts[c];
      if (chart.x + chart.w > photo.cols || chart.y + chart.h > photo.rows)
        throw Error(page.photos[p], "is smaller than its camera says (" + std::to_string(photo.cols) + "x" + std::to_string(photo.rows) + ")");
      drawChart(chart, photo, page.padding, page.level_seams, out);
    }
  });
  for (const PageCell& cell : page.cells)
    out(cv::Rect(cell.x, cell.y, page.cell, page.cell)).setTo(cv::Scalar(cell.colour[0], cell.colour[1], cell.colour[2]));
  return out;
}

std::string serializeTexturePage(const TexturePage& page) {
  Writer w;
  size_t size = 64 + 20 * page.cells.size();
  for (const auto& name : page.photos) size += 4 + name.size();
  for (const PageChart& c : page.charts) size += 36 + 20 * c.points.size() + 12 * c.faces.size();
  w.reserve(size);
  w.putBytes(kMagic, sizeof kMagic);
  w.put<int32_t>(page.side), w.put<int32_t>(page.cell), w.put<int32_t>(page.padding), w.put<int32_t>(page.level_seams ? 1 : 0);
  w.put<uint32_t>(uint32_t(page.photos.size()));
  for (const auto& name : page.photos) w.put<uint32_t>(uint32_t(name.size())), w.putBytes(name.data(), name.size());
  w.put<uint32_t>(uint32_t(page.charts.size()));
  for (const PageChart& c : page.charts) {
    for (int v : {c.photo, c.x, c.y, c.w, c.h, c.px, c.py}) w.put<int32_t>(v);
    w.put<uint32_t>(uint32_t(c.points.size()));
    for (size_t i = 0; i < c.points.size(); ++i) {
      const float v[5] = {c.points[i].x(), c.points[i].y(), c.offsets[i][0], c.offsets[i][1], c.offsets[i][2]};
      w.putBytes(v, sizeof v);
    }
    w.put<uint32_t>(uint32_t(c.faces.size()));
    w.putBytes(c.faces.data(), c.faces.size() * sizeof(Eigen::Vector3i));
  }
  w.put<uint32_t>(uint32_t(page.cells.size()));
  for (const PageCell& c : page.cells) w.put<int32_t>(c.x), w.put<int32_t>(c.y), w.put<float>(c.colour[0]), w.put<float>(c.colour[1]), w.put<float>(c.colour[2]);
  return w.take();
}

TexturePage parseTexturePage(const std::string& bytes, const std::string& source) {
  Reader r(bytes, source);
  char magic[sizeof kMagic];
  r.getBytes(magic, sizeof magic);
  if (std::memcmp(magic, kMagic, sizeof kMagic) != 0) r.fail("is not one (or of another version)");
  TexturePage page;
  page.side = r.get<int32_t>(), page.cell = r.get<int32_t>(), page.padding = r.get<int32_t>(), page.level_seams = r.get<int32_t>() != 0;
  if (page.side < 1 || page.side > 65536 || page.cell < 1 || page.cell > page.side || page.padding < 0 || page.padding > 1024)
    r.fail("has impossible sizes");
  page.photos.resize(r.count(4));
  for (auto& name : page.photos) {
    name.resize(r.count(1));
    r.getBytes(name.data(), name.size());
  }
  const auto inside = [&](long x, long y, long w, long h) { return x >= 0 && y >= 0 && w > 0 && h > 0 && x + w <= page.side && y + h <= page.side; };
  page.charts.resize(r.count(7 * 4 + 8));
  for (PageChart& c : page.charts) {
    int32_t v[7];
    for (auto& x : v) x = r.get<int32_t>();
    c.photo = v[0], c.x = v[1], c.y = v[2], c.w = v[3], c.h = v[4], c.px = v[5], c.py = v[6];
    if (c.photo < 0 || size_t(c.photo) >= page.photos.size() || c.x < 0 || c.y < 0 || !inside(c.px, c.py, c.w, c.h))
      r.fail("has a chart outside its page or photo");
    const size_t points = r.count(5 * 4);
    c.points.resize(points);
    c.offsets.resize(points);
    for (size_t i = 0; i < points; ++i) {
      float v[5];
      r.getBytes(v, sizeof v);
      for (float x : v)
        if (!std::isfinite(x) || std::abs(x) > 1e7f) r.fail("has a point or a colour that is not a number");
      c.points[i] = {v[0], v[1]}, c.offsets[i] = {v[2], v[3], v[4]};
    }
    c.faces.resize(r.count(sizeof(Eigen::Vector3i)));
    r.getBytes(c.faces.data(), c.faces.size() * sizeof(Eigen::Vector3i));
    for (const auto& t : c.faces)
      if (t.minCoeff() < 0 || size_t(t.maxCoeff()) >= points) r.fail("has a face whose corners are not its chart's");
  }
  page.cells.resize(r.count(5 * 4));
  for (PageCell& c : page.cells) {
    c.x = r.get<int32_t>(), c.y = r.get<int32_t>();
    for (int k = 0; k < 3; ++k) c.colour[k] = r.get<float>();
    if (!inside(c.x, c.y, page.cell, page.cell)) r.fail("has a cell outside its page");
  }
  if (!r.atEnd()) r.fail("has bytes after its end");
  return page;
}

TexturePage readTexturePage(const std::filesystem::path& path) { return parseTexturePage(readTextFile(path), path.string()); }

}  // namespace parallax
