#include "support/test_support.h"

#include <fstream>

#include <sqlite3.h>

#include "eval/synthetic_scene.h"
#include "mesh/holes.h"
#include "mesh/mesh_cleanup.h"

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "base/error.h"
#include "base/memory_tuning.h"
#include "base/openmp_wait.h"
#include "io/model_io.h"
#include "io/ply_mesh.h"
#include "mvs/dense_view.h"
#include "texture/rasterizer.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <map>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <sys/wait.h>

namespace parallax::test {

fs::path datasetsDir() {
  if (const char* env = std::getenv("PARALLAX_DATASETS")) return env;
  return fs::path(PARALLAX_SOURCE_DIR) / ".." / "shared" / "datasets";
}

bool inCI() {
  const char* ci = std::getenv("CI");
  return ci && std::string(ci) == "true";
}

fs::path requireDataset(const std::string& name) {
  const fs::path p = datasetsDir() / name;
  if (fs::is_directory(p)) return p;
  return {};
}

TempDir::TempDir(const std::string& tag) {
  std::random_device rd;
  path_ = fs::temp_directory_path() / ("parallax-test-" + tag + "-" + std::to_string(rd()));
  fs::create_directories(path_);
}

TempDir::~TempDir() {
  std::error_code ec;
  if (!std::getenv("PARALLAX_KEEP_TEST_DIRS")) fs::remove_all(path_, ec);
}

Similarity similarityToTruth(const Reconstruction& ours, const Reconstruction& truth, size_t* matched) {
  std::map<std::string, Eigen::Vector3d> true_centres;
  for (const auto& [id, img] : truth.images) true_centres[img.name] = img.center();
  std::vector<Eigen::Vector3d> src, dst;
  for (const auto& [id, img] : ours.images) {
    const auto t = true_centres.find(img.name);
    if (img.registered && t != true_centres.end()) src.push_back(img.center()), dst.push_back(t->second);
  }
  if (matched) *matched = src.size();
  return estimateSimilarity(src, dst);
}

Project runAll(const fs::path& images_dir, const fs::path& project_dir, const nlohmann::json& overrides,
               const std::string& preset, const std::string& last_stage) {
  Pipeline pipeline;
  Project project = Project::create(project_dir, images_dir);
  project.preset = preset;
  for (const auto& name : pipeline.stageNames()) {
    const nlohmann::json o = overrides.contains(name) ? overrides.at(name) : nlohmann::json::object();
    pipeline.runStage(project, name, o, Progress());
    if (name == last_stage) break;
  }
  return project;
}

double texturedPhotoDifference(const Project& project, size_t view, double* coverage, const fs::path& save_png) {
  const TriangleMesh mesh = readMeshPly(project.textureDir() / "model.ply");
  std::vector<cv::Mat> pages;
  for (const auto& p : mesh.pages) pages.push_back(cv::imread((project.textureDir() / p).string(), cv::IMREAD_COLOR));
  const auto views = denseViewsOf(readColmapText(project.denseDir() / "sparse"));
  if (view >= views.size()) throw Error("view " + std::to_string(view), "not in the dense workspace");
  const cv::Mat photo = cv::imread((project.denseDir() / "images" / views[view].name).string(), cv::IMREAD_COLOR);
  cv::Mat covered;
  const cv::Mat rendered = renderTextured(mesh, pages, views[view], &covered);
  if (!save_png.empty()) cv::imwrite(save_png.string(), rendered);
  cv::Mat diff;
  cv::absdiff(rendered, photo, diff);
  const cv::Scalar mean = cv::mean(diff, covered);
  if (coverage) *coverage = cv::countNonZero(covered) / double(covered.total());
  return (mean[0] + mean[1] + mean[2]) / 3.0;
}

int runCommand(const std::string& cmd, std::string* output) {
  const std::string full = cmd + " 2>&1";
  FILE* pipe = popen(full.c_str(), "r");
  if (!pipe) return -1;
  std::array<char, 4096> buf;
  std::string out;
  while (fgets(buf.data(), buf.size(), pipe)) out += buf.data();
  const int status = pclose(pipe);
  if (output) *output = out;
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// Test binaries mesh in-process: the same OpenMP wait policy as the applications (base/openmp_wait.h).
[[maybe_unused]] const bool kPassiveOpenMp = (restartWithPassiveOpenMpWait(), true);
[[maybe_unused]] const bool kMemoryTuned = tuneMemoryAllocator(ProcessLife::Interactive);

std::string cliPath() { return PARALLAX_CLI; }

void copyKittiFrames(const fs::path& kitti, const fs::path& dir, int frames) {
  fs::create_directories(dir / "l");
  fs::create_directories(dir / "r");
  std::ifstream in(kitti / "poses.txt");
  std::ofstream poses(dir / "poses.txt");
  std::string line;
  for (int i = 0; i < frames && std::getline(in, line); ++i) {
    char name[16];
    std::snprintf(name, sizeof name, "%06d.png", i);
    fs::copy_file(kitti / "image_l" / name, dir / "l" / name, fs::copy_options::overwrite_existing);
    fs::copy_file(kitti / "image_r" / name, dir / "r" / name, fs::copy_options::overwrite_existing);
    poses << line << "\n";
  }
  fs::copy_file(kitti / "calib.txt", dir / "calib.txt", fs::copy_options::overwrite_existing);
}

int spoilPhotos(const fs::path& from, const fs::path& to, double gain, double noise_sigma, unsigned seed) {
  fs::create_directories(to);
  int changed = 0;
  std::mt19937 rng(seed);
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(from))
    if (e.is_regular_file()) files.push_back(e.path());
  std::sort(files.begin(), files.end());  // the same draw for the same folder
  for (const fs::path& f : files) {
    std::string ext = f.extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), ::tolower);
    if (ext != ".png" && ext != ".jpg" && ext != ".jpeg") {
      fs::copy_file(f, to / f.filename(), fs::copy_options::overwrite_existing);
      continue;
    }
    cv::Mat m = cv::imread(f.string(), cv::IMREAD_UNCHANGED);
    if (m.empty() || m.depth() != CV_8U) throw std::runtime_error(f.string() + ": not an 8-bit photo");
    const int colour = m.channels() == 2 || m.channels() == 4 ? m.channels() - 1 : m.channels();
    std::normal_distribution<double> noise(0.0, noise_sigma);
    for (int y = 0; y < m.rows; ++y) {
      uint8_t* p = m.ptr<uint8_t>(y);
      for (int x = 0; x < m.cols; ++x, p += m.channels())
        for (int c = 0; c < colour; ++c) p[c] = cv::saturate_cast<uint8_t>(p[c] * gain + (noise_sigma > 0 ? noise(rng) : 0.0));
    }
    // A JPEG keeps its name (the cameras and truth files name it) but holds lossless PNG data;
    // OpenCV's reader and Parallax's decoder both look at the bytes, not the name.
    std::vector<uchar> bytes;
    cv::imencode(".png", m, bytes);
    std::ofstream(to / f.filename(), std::ios::binary).write(reinterpret_cast<const char*>(bytes.data()), bytes.size());
    ++changed;
  }
  return changed;
}

std::vector<Eigen::Vector3f> cutRoundHoles(TriangleMesh& mesh, size_t count, float radius, float spacing, float rim_clearance,
                                           const std::function<bool(const Eigen::Vector3f&)>& accept) {
  std::vector<Eigen::Vector3f> rims;
  if (rim_clearance > 0)
    for (const auto& h : findHoles(mesh))
      for (int v : h.loop) rims.push_back(mesh.vertices[v]);
  std::vector<Eigen::Vector3f> centres;
  for (size_t v = 0; v < mesh.vertices.size() && centres.size() < count; v += 997) {
    const Eigen::Vector3f& p = mesh.vertices[v];
    if (accept && !accept(p)) continue;
    bool far = true;
    for (const auto& r : rims) far = far && (r - p).norm() > rim_clearance;
    for (const auto& c : centres) far = far && (c - p).norm() > spacing;
    if (far) centres.push_back(p);
  }
  std::vector<bool> keep(mesh.faces.size(), true);
  for (size_t f = 0; f < mesh.faces.size(); ++f)
    for (const auto& c : centres)
      for (int k = 0; k < 3; ++k)
        if ((mesh.vertices[mesh.faces[f][k]] - c).norm() < radius) keep[f] = false;
  mesh.keepFaces(keep);
  CleanupOptions co;
  CleanupReport cr;
  cleanMesh(mesh, co, Progress(), cr);
  return centres;
}

std::string tableDigest(const fs::path& db_path, const std::string& table) {
  sqlite3* db = nullptr;
  if (sqlite3_open_v2(db_path.c_str(), &db, SQLITE_OPEN_READONLY, nullptr) != SQLITE_OK) {
    sqlite3_close(db);
    return "<cannot open>";
  }
  sqlite3_stmt* st = nullptr;
  std::string all;
  size_t rows = 0;
  if (sqlite3_prepare_v2(db, ("SELECT * FROM " + table + " ORDER BY 1;").c_str(), -1, &st, nullptr) == SQLITE_OK) {
    while (sqlite3_step(st) == SQLITE_ROW) {
      ++rows;
      for (int c = 0; c < sqlite3_column_count(st); ++c) {
        const void* p = sqlite3_column_blob(st, c);
        all.append(static_cast<const char*>(p ? p : ""), static_cast<size_t>(sqlite3_column_bytes(st, c)));
        all += '\x1f';
      }
    }
  } else {
    all = "<no table>";
  }
  sqlite3_finalize(st);
  sqlite3_close(db);
  return std::to_string(rows) + " rows, " + std::to_string(std::hash<std::string>{}(all));
}

bool haveClient(const std::string& name) { return runCommand("command -v " + name + " >/dev/null") == 0; }

nlohmann::json blenderCounts(const fs::path& file) {
  std::string out;
  const int rc = runCommand("blender -b --python " + std::string(PARALLAX_SOURCE_DIR) + "/tests/clients/blender_counts.py -- " +
                            file.string(), &out);
  const auto at = out.find("PARALLAX {");
  if (rc != 0 || at == std::string::npos) return {{"error", out.substr(out.size() > 2000 ? out.size() - 2000 : 0)}};
  return nlohmann::json::parse(out.substr(at + 9, out.find('\n', at) - at - 9));
}

bool meshlabCounts(const fs::path& in, const fs::path& scratch, size_t* vertices, size_t* faces, std::string* log) {
  const fs::path out = scratch / (in.stem().string() + "_meshlab.ply");
  const int rc = runCommand("xvfb-run -a meshlabserver -i " + in.string() + " -o " + out.string(), log);
  if (rc != 0 || !fs::exists(out)) return false;
  const TriangleMesh m = readMeshPly(out);
  *vertices = m.vertices.size(), *faces = m.faces.size();
  return true;
}

}  // namespace parallax::test
