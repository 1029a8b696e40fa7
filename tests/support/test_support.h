#pragma once
// Helpers shared by the tests: where the real data sets are, scratch folders, running stages.
#include <filesystem>
#include <functional>
#include <string>

#include <nlohmann/json.hpp>

#include "geometry/pose_estimation.h"
#include "mesh/triangle_mesh.h"
#include "pipeline/pipeline.h"
#include "scene/reconstruction.h"

namespace parallax::test {

namespace fs = std::filesystem;

// ../shared/datasets beside the source tree, or $PARALLAX_DATASETS.
fs::path datasetsDir();
// The data set folder; when missing, GTEST_SKIP outside CI and a failure in CI (CI=true).
// Returns empty path when the caller must return.
fs::path requireDataset(const std::string& name);
bool inCI();

// A fresh, empty folder under the system temp dir, removed by the destructor.
class TempDir {
 public:
  explicit TempDir(const std::string& tag);
  ~TempDir();
  const fs::path& path() const { return path_; }
  fs::path operator/(const std::string& s) const { return path_ / s; }

 private:
  fs::path path_;
};

// The similarity that takes a model's frame to the truth's, from the registered cameras' centres
// (matched by photo name); *matched gets how many took part.
Similarity similarityToTruth(const Reconstruction& ours, const Reconstruction& truth, size_t* matched = nullptr);

// Runs the stages up to last_stage (sparse by default) on images_dir into project_dir with the given
// overrides ({"stage": {...}}).
Project runAll(const fs::path& images_dir, const fs::path& project_dir, const nlohmann::json& overrides = {},
               const std::string& preset = "balanced", const std::string& last_stage = "sfm");

// The project's textured model (texture/model.ply) drawn from its undistorted view number `view`
// (dense/sparse), against that photo: the mean absolute colour difference (0-255) over the pixels
// the model covers; *coverage gets the covered share of the frame. Writes the drawing to save_png
// when given.
double texturedPhotoDifference(const Project& project, size_t view, double* coverage, const fs::path& save_png = {});

// Cuts `count` round holes of `radius` into a mesh around vertices at least `spacing` apart and
// `rim_clearance` from any rim it has, that `accept` takes (all when empty), then repairs what a cut
// pinched (as the holes stage does). Returns the centres; fewer than count when there is no room.
std::vector<Eigen::Vector3f> cutRoundHoles(TriangleMesh& mesh, size_t count, float radius, float spacing, float rim_clearance,
                                           const std::function<bool(const Eigen::Vector3f&)>& accept = {});

// The first `frames` frames of a KITTI odometry folder copied into dir: l/ and r/ (NNNNNN.png),
// poses.txt (their poses) and calib.txt, a sequence of its own to cut down or spoil.
void copyKittiFrames(const fs::path& kitti, const fs::path& dir, int frames);

// Photos as a dim room or a high ISO takes them: every file of `from` copied into `to`, the PNG and
// JPEG photos with their grey levels (not the alpha) multiplied by `gain` and Gaussian noise of
// `noise_sigma` grey levels added (a seeded draw), rounded to 8 bits as a camera writes them; JPEGs
// are written as PNG under the same name so that no second compression blurs the comparison.
// Returns the number of photos changed.
int spoilPhotos(const fs::path& from, const fs::path& to, double gain, double noise_sigma, unsigned seed = 1);

// A client program that must be there in CI (install-deps installs it), and may be missing elsewhere.
bool haveClient(const std::string& name);
// What Blender 3.4 (`blender -b`) sees in a model file: {"faces", "vertices", "images", "colours"}, or
// {"error": its output} when it fails.
nlohmann::json blenderCounts(const fs::path& file);
// meshlabserver loads `in` and saves it as PLY into scratch; the counts of what it saved.
bool meshlabCounts(const fs::path& in, const fs::path& scratch, size_t* vertices, size_t* faces, std::string* log);

// A table of a project's database.db as "N rows, <hash of every row in key order>": equal for equal
// contents whatever order the rows were written in.
std::string tableDigest(const fs::path& db, const std::string& table);

// Runs a shell command, returns its exit code; stdout+stderr go to *output when given.
int runCommand(const std::string& cmd, std::string* output = nullptr);
std::string cliPath();

}  // namespace parallax::test

// Declares `var` as the data set's folder; skips the test with the reason when the data set is
// missing, except in CI (CI=true), where real-data tests must run and a missing data set fails.
#define PARALLAX_REQUIRE_DATASET(var, name)                                                          \
  const ::std::filesystem::path var = ::parallax::test::requireDataset(name);                       \
  if (var.empty()) {                                                                                \
    if (::parallax::test::inCI()) FAIL() << "data set " << name << " missing under "               \
                                          << ::parallax::test::datasetsDir() << " (required in CI)"; \
    else GTEST_SKIP() << "data set " << name << " not found under " << ::parallax::test::datasetsDir() \
                      << " (set PARALLAX_DATASETS)";                                               \
  }
