#pragma once
// The feature/match store, in COLMAP 3.8's SQLite schema so that `colmap mapper` reads it directly.
// All coordinates cross this boundary in COLMAP's pixel convention (+0.5); callers see OpenCV's.
#include <Eigen/Core>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include <opencv2/core.hpp>

#include "camera/camera.h"

struct sqlite3;

namespace parallax {

struct Keypoint {
  float x = 0, y = 0, scale = 1, orientation = 0;
};

// A keypoint's colour in its photo (bilinear, rounded); valid = 0 where the photo has no 2 x 2
// neighbourhood around it (its last row or column). Kept in a table of Parallax's own, which COLMAP
// ignores, so that the sparse points are coloured without reading the photos again.
struct KeypointColour {
  uint8_t r = 0, g = 0, b = 0, valid = 0;
};

using FeatureMatch = std::pair<uint32_t, uint32_t>;  // indices into image 1 and image 2 features

// COLMAP's two-view configuration codes.
enum class TwoViewConfig : int {
  Undefined = 0, Degenerate = 1, Calibrated = 2, Uncalibrated = 3, Planar = 4,
  Panoramic = 5, PlanarOrPanoramic = 6, Watermark = 7, Multiple = 8
};

struct TwoViewGeometry {
  TwoViewConfig config = TwoViewConfig::Undefined;
  std::vector<FeatureMatch> inliers;
  Eigen::Matrix3d F = Eigen::Matrix3d::Zero(), E = Eigen::Matrix3d::Zero(), H = Eigen::Matrix3d::Zero();
};

struct DbImage {
  int image_id = -1;
  std::string name;
  int camera_id = -1;
};

uint64_t pairId(int id1, int id2);
std::pair<int, int> pairIdToImages(uint64_t pair_id);

// COLMAP 3.8's layout in SQLite. WAL journal while open for writing (a killed writer loses only its
// open transaction); back to a plain single file when closed.
class Database {
 public:
  // Durable: the project's database (WAL, each commit synced). Scratch: a file written under a
  // temporary name and renamed when whole (writeDatabaseAtomic), which a failure deletes: no journal
  // and no syncs while it fills (a stage's task files synced some 30 times each). ReadOnly: a
  // finished file read back (a task's output): opened read-only, nothing written, nothing synced.
  enum class Mode { Durable, Scratch, ReadOnly };
  explicit Database(const std::filesystem::path& path, Mode mode = Mode::Durable);  // opens or creates; creates the schema
  ~Database();
  Database(const Database&) = delete;
  Database& operator=(const Database&) = delete;

  // Transactions: a stage writes inside one and rolls back on cancel or error.
  void begin();
  void commit();
  void rollback();

  void clearAll();
  void clearFeatures();  // keypoints, descriptors and everything downstream
  void clearMatches();   // matches and two-view geometries
  void clearKeypointColours();

  int addCamera(const Camera& camera);
  std::map<int, Camera> readCameras() const;
  int addImage(const std::string& name, int camera_id);
  std::vector<DbImage> readImages() const;

  void writeKeypoints(int image_id, const std::vector<Keypoint>& kps);
  std::vector<Keypoint> readKeypoints(int image_id) const;
  void writeDescriptors(int image_id, const cv::Mat& desc);  // N x 128 CV_8U
  cv::Mat readDescriptors(int image_id) const;
  void writeKeypointColours(int image_id, const std::vector<KeypointColour>& colours);
  // Empty where none were stored (a database from COLMAP or from an older Parallax).
  std::vector<KeypointColour> readKeypointColours(int image_id) const;

  // matches are ordered (feature in image1, feature in image2); stored in COLMAP's min-id-first order
  void writeMatches(int image_id1, int image_id2, const std::vector<FeatureMatch>& matches);
  std::map<std::pair<int, int>, std::vector<FeatureMatch>> readAllMatches() const;
  void writeTwoViewGeometry(int image_id1, int image_id2, const TwoViewGeometry& g);
  // Keys are (smaller id, larger id) and inliers are in that order.
  std::map<std::pair<int, int>, TwoViewGeometry> readAllTwoViewGeometries() const;

  int countRows(const std::string& table) const;

  // Stage stamps, written in the stage's own transaction: project.json records the same token, so
  // a database rewritten after project.json (a run killed in between) is told apart.
  void setStageStamp(const std::string& stage, const std::string& stamp);
  void clearStageStamps(const std::vector<std::string>& stages);
  // Read-only; empty when the file, the table or the row is missing.
  static std::string readStageStamp(const std::filesystem::path& path, const std::string& stage);
  // Empty when SQLite's integrity check passes, else what it found (read-only).
  static std::string integrityProblem(const std::filesystem::path& path);

 private:
  void exec(const std::string& sql) const;
  bool hasTable(const std::string& table) const;
  bool has_colours_ = false;  // parallax_keypoint_colours exists (looked up once, at open)
  void checkColumns() const;
  sqlite3* db_ = nullptr;
  Mode mode_ = Mode::Durable;
  std::string path_;
};

// A new database file written whole: fill() writes into it inside one transaction under a
// temporary name, which is renamed to `path` once closed (a task's output, pipeline/executor.h).
void writeDatabaseAtomic(const std::filesystem::path& path, const std::function<void(Database&)>& fill);
// Renames the finished database `tmp` to `path`, removing the old file's journals (-journal, -wal,
// -shm) first: one left by a killed writer would otherwise be played back into the new file.
void replaceDatabaseFile(const std::filesystem::path& tmp, const std::filesystem::path& path);

}  // namespace parallax
