#include "io/photo_handoff.h"

#include <map>
#include <mutex>
#include <string>
#include <system_error>

namespace parallax::photo_handoff {

namespace fs = std::filesystem;

namespace {

struct Kept {
  uintmax_t size;
  fs::file_time_type mtime;
  cv::Mat colour;
};

struct Handoff {
  std::mutex m;
  size_t budget = 0;
  size_t held = 0;
  std::map<std::string, Kept> photos;
};

Handoff& handoff() {
  static Handoff h;
  return h;
}

bool stampOf(const fs::path& file, uintmax_t* size, fs::file_time_type* mtime) {
  std::error_code ec;
  *size = fs::file_size(file, ec);
  if (ec) return false;
  *mtime = fs::last_write_time(file, ec);
  return !ec;
}

std::string keyOf(const fs::path& file) { return file.lexically_normal().string(); }

}  // namespace

void enable(size_t budget_bytes) {
  std::lock_guard<std::mutex> lock(handoff().m);
  handoff().budget = budget_bytes;
}

bool enabled() {
  std::lock_guard<std::mutex> lock(handoff().m);
  return handoff().budget > 0;
}

void put(const fs::path& file, const cv::Mat& colour) {
  if (colour.empty() || !enabled()) return;
  Kept k{0, {}, colour};
  if (!stampOf(file, &k.size, &k.mtime)) return;
  const size_t bytes = colour.total() * colour.elemSize();
  Handoff& h = handoff();
  std::lock_guard<std::mutex> lock(h.m);
  if (h.held + bytes > h.budget) return;
  auto [it, inserted] = h.photos.try_emplace(keyOf(file), std::move(k));
  if (inserted) h.held += bytes;
}

cv::Mat take(const fs::path& file) {
  Handoff& h = handoff();
  Kept k;
  {
    std::lock_guard<std::mutex> lock(h.m);
    auto it = h.photos.find(keyOf(file));
    if (it == h.photos.end()) return {};
    k = std::move(it->second);
    h.photos.erase(it);
    h.held -= k.colour.total() * k.colour.elemSize();
  }
  uintmax_t size = 0;
  fs::file_time_type mtime;
  if (!stampOf(file, &size, &mtime) || size != k.size || mtime != k.mtime) return {};
  return k.colour;
}

void clear() {
  Handoff& h = handoff();
  std::map<std::string, Kept> gone;
  {
    std::lock_guard<std::mutex> lock(h.m);
    gone.swap(h.photos);
    h.held = 0;
  }
}

size_t bytesHeld() {
  std::lock_guard<std::mutex> lock(handoff().m);
  return handoff().held;
}

}  // namespace parallax::photo_handoff
