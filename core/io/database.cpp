#include "io/database.h"

#include <sqlite3.h>

#include <Eigen/LU>

#include <algorithm>
#include <cstring>

#include "base/atomic_file.h"
#include "base/error.h"

#include <cerrno>

namespace parallax {

namespace {
constexpr uint64_t kMaxImageId = 2147483647;

const char* kSchema = R"SQL(
CREATE TABLE IF NOT EXISTS cameras (camera_id INTEGER PRIMARY KEY AUTOINCREMENT NOT NULL, model INTEGER NOT NULL,
  width INTEGER NOT NULL, height INTEGER NOT NULL, params BLOB, prior_focal_length INTEGER NOT NULL);
CREATE TABLE IF NOT EXISTS images (image_id INTEGER PRIMARY KEY AUTOINCREMENT NOT NULL, name TEXT NOT NULL UNIQUE,
  camera_id INTEGER NOT NULL, prior_qw REAL, prior_qx REAL, prior_qy REAL, prior_qz REAL, prior_tx REAL,
  prior_ty REAL, prior_tz REAL, CONSTRAINT image_id_check CHECK(image_id >= 0 and image_id < 2147483647),
  FOREIGN KEY(camera_id) REFERENCES cameras(camera_id));
CREATE UNIQUE INDEX IF NOT EXISTS index_name ON images(name);
CREATE TABLE IF NOT EXISTS keypoints (image_id INTEGER PRIMARY KEY NOT NULL, rows INTEGER NOT NULL,
  cols INTEGER NOT NULL, data BLOB, FOREIGN KEY(image_id) REFERENCES images(image_id) ON DELETE CASCADE);
CREATE TABLE IF NOT EXISTS descriptors (image_id INTEGER PRIMARY KEY NOT NULL, rows INTEGER NOT NULL,
  cols INTEGER NOT NULL, data BLOB, FOREIGN KEY(image_id) REFERENCES images(image_id) ON DELETE CASCADE);
CREATE TABLE IF NOT EXISTS matches (pair_id INTEGER PRIMARY KEY NOT NULL, rows INTEGER NOT NULL,
  cols INTEGER NOT NULL, data BLOB);
CREATE TABLE IF NOT EXISTS two_view_geometries (pair_id INTEGER PRIMARY KEY NOT NULL, rows INTEGER NOT NULL,
  cols INTEGER NOT NULL, data BLOB, config INTEGER NOT NULL, F BLOB, E BLOB, H BLOB, qvec BLOB, tvec BLOB);
CREATE TABLE IF NOT EXISTS parallax_stamps (stage TEXT PRIMARY KEY NOT NULL, stamp TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS parallax_keypoint_colours (image_id INTEGER PRIMARY KEY NOT NULL, rows INTEGER NOT NULL,
  data BLOB, FOREIGN KEY(image_id) REFERENCES images(image_id) ON DELETE CASCADE);
)SQL";

// The columns Parallax reads and writes, per table: a database from another COLMAP version that
// lacks one is refused by name instead of failing on the first query.
const std::pair<const char*, std::vector<const char*>> kColumns[] = {
    {"cameras", {"camera_id", "model", "width", "height", "params", "prior_focal_length"}},
    {"images", {"image_id", "name", "camera_id"}},
    {"keypoints", {"image_id", "rows", "cols", "data"}},
    {"descriptors", {"image_id", "rows", "cols", "data"}},
    {"matches", {"pair_id", "rows", "cols", "data"}},
    {"two_view_geometries", {"pair_id", "rows", "cols", "data", "config", "F", "E", "H"}},
};

// RAII prepared statement.
class Stmt {
 public:
  Stmt(sqlite3* db, const std::string& sql, const std::string& ctx) : ctx_(ctx) {
    if (sqlite3_prepare_v2(db, sql.c_str(), -1, &s_, nullptr) != SQLITE_OK)
      throw Error(ctx, std::string("SQL prepare failed: ") + sqlite3_errmsg(db));
  }
  ~Stmt() { sqlite3_finalize(s_); }
  sqlite3_stmt* get() { return s_; }
  void bindInt(int i, int64_t v) { sqlite3_bind_int64(s_, i, v); }
  void bindBlob(int i, const void* p, size_t n) { sqlite3_bind_blob(s_, i, p, static_cast<int>(n), SQLITE_TRANSIENT); }
  void bindText(int i, const std::string& t) { sqlite3_bind_text(s_, i, t.c_str(), -1, SQLITE_TRANSIENT); }
  void bindNull(int i) { sqlite3_bind_null(s_, i); }
  bool step() {
    int rc = sqlite3_step(s_);
    if (rc == SQLITE_ROW) return true;
    if (rc == SQLITE_DONE) return false;
    if (rc == SQLITE_FULL) throwWriteFailure(ctx_, ctx_, ENOSPC);
    throw Error(ctx_, std::string("SQL step failed: ") + sqlite3_errmsg(sqlite3_db_handle(s_)));
  }
  int64_t colInt(int i) { return sqlite3_column_int64(s_, i); }
  std::string colText(int i) { auto p = sqlite3_column_text(s_, i); return p ? reinterpret_cast<const char*>(p) : ""; }
  template <typename T>
  std::vector<T> colBlob(int i) {
    const void* p = sqlite3_column_blob(s_, i);
    const int n = sqlite3_column_bytes(s_, i);
    std::vector<T> out(n / sizeof(T));
    if (p && n) std::memcpy(out.data(), p, out.size() * sizeof(T));
    return out;
  }

 private:
  sqlite3_stmt* s_ = nullptr;
  std::string ctx_;
};

void bindMatrix(Stmt& st, int i, const Eigen::Matrix3d& m) {
  // COLMAP stores matrices row-major.
  Eigen::Matrix<double, 3, 3, Eigen::RowMajor> r = m;
  st.bindBlob(i, r.data(), 9 * sizeof(double));
}
Eigen::Matrix3d blobMatrix(Stmt& st, int i) {
  auto v = st.colBlob<double>(i);
  Eigen::Matrix3d m = Eigen::Matrix3d::Zero();
  if (v.size() == 9) m = Eigen::Map<Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(v.data());
  return m;
}

std::vector<uint32_t> flattenMatches(const std::vector<FeatureMatch>& m, bool swap) {
  std::vector<uint32_t> out(2 * m.size());
  for (size_t i = 0; i < m.size(); ++i) {
    out[2 * i] = swap ? m[i].second : m[i].first;
    out[2 * i + 1] = swap ? m[i].first : m[i].second;
  }
  return out;
}
std::vector<FeatureMatch> unflatten(const std::vector<uint32_t>& v) {
  std::vector<FeatureMatch> m(v.size() / 2);
  for (size_t i = 0; i < m.size(); ++i) m[i] = {v[2 * i], v[2 * i + 1]};
  return m;
}
}  // namespace

uint64_t pairId(int id1, int id2) {
  const uint64_t a = std::min(id1, id2), b = std::max(id1, id2);
  return kMaxImageId * a + b;
}
std::pair<int, int> pairIdToImages(uint64_t pid) {
  return {static_cast<int>(pid / kMaxImageId), static_cast<int>(pid % kMaxImageId)};
}

Database::Database(const std::filesystem::path& path, Mode mode) : path_(path.string()), mode_(mode) {
  const int flags = mode == Mode::ReadOnly ? SQLITE_OPEN_READONLY : SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE;
  if (sqlite3_open_v2(path_.c_str(), &db_, flags, nullptr) != SQLITE_OK) {
    std::string msg = db_ ? sqlite3_errmsg(db_) : "out of memory";
    sqlite3_close(db_);
    db_ = nullptr;
    throw Error(path_, "cannot open database (" + msg + ")");
  }
  sqlite3_busy_timeout(db_, 5000);
  try {
    if (mode != Mode::ReadOnly) {
      exec(mode == Mode::Scratch ? "PRAGMA journal_mode=OFF; PRAGMA synchronous=OFF;" : "PRAGMA journal_mode=WAL;");
      exec(kSchema);
    }
    checkColumns();
    has_colours_ = hasTable("parallax_keypoint_colours");
  } catch (...) {
    sqlite3_close(db_);
    db_ = nullptr;
    throw;
  }
}

void Database::checkColumns() const {
  for (const auto& [table, cols] : kColumns) {
    std::vector<std::string> have;
    Stmt st(db_, std::string("PRAGMA table_info(") + table + ");", path_);
    while (st.step()) have.push_back(st.colText(1));
    for (const char* c : cols)
      if (std::find(have.begin(), have.end(), c) == have.end())
        throw Error(path_, std::string("made by another COLMAP version: table '") + table + "' has no column '" + c +
                               "' (Parallax reads and writes COLMAP 3.8's layout); move it away and run import again");
  }
}

void Database::setStageStamp(const std::string& stage, const std::string& stamp) {
  Stmt st(db_, "INSERT OR REPLACE INTO parallax_stamps (stage, stamp) VALUES (?, ?);", path_);
  st.bindText(1, stage);
  st.bindText(2, stamp);
  st.step();
}

void Database::clearStageStamps(const std::vector<std::string>& stages) {
  for (const auto& s : stages) {
    Stmt st(db_, "DELETE FROM parallax_stamps WHERE stage = ?;", path_);
    st.bindText(1, s);
    st.step();
  }
}

namespace {
// A read-only connection that never creates the file.
struct ReadOnly {
  sqlite3* db = nullptr;
  explicit ReadOnly(const std::filesystem::path& path) {
    if (sqlite3_open_v2(path.c_str(), &db, SQLITE_OPEN_READONLY, nullptr) != SQLITE_OK) {
      sqlite3_close(db);
      db = nullptr;
    } else {
      sqlite3_busy_timeout(db, 5000);
    }
  }
  ~ReadOnly() { sqlite3_close(db); }
};
}  // namespace

std::string Database::readStageStamp(const std::filesystem::path& path, const std::string& stage) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) return "";
  ReadOnly ro(path);
  if (!ro.db) return "";
  sqlite3_stmt* st = nullptr;
  std::string out;
  if (sqlite3_prepare_v2(ro.db, "SELECT stamp FROM parallax_stamps WHERE stage = ?;", -1, &st, nullptr) == SQLITE_OK) {
    sqlite3_bind_text(st, 1, stage.c_str(), -1, SQLITE_TRANSIENT);
    if (sqlite3_step(st) == SQLITE_ROW && sqlite3_column_text(st, 0))
      out = reinterpret_cast<const char*>(sqlite3_column_text(st, 0));
  }
  sqlite3_finalize(st);
  return out;
}

std::string Database::integrityProblem(const std::filesystem::path& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) return "missing";
  ReadOnly ro(path);
  if (!ro.db) return "cannot be opened";
  sqlite3_stmt* st = nullptr;
  if (sqlite3_prepare_v2(ro.db, "PRAGMA integrity_check;", -1, &st, nullptr) != SQLITE_OK) {
    std::string msg = sqlite3_errmsg(ro.db);
    return msg;
  }
  std::string out;
  while (sqlite3_step(st) == SQLITE_ROW) {
    const auto* t = sqlite3_column_text(st, 0);
    const std::string line = t ? reinterpret_cast<const char*>(t) : "";
    if (line != "ok") out += (out.empty() ? "" : "; ") + line;
  }
  if (out.empty() && sqlite3_errcode(ro.db) != SQLITE_OK && sqlite3_errcode(ro.db) != SQLITE_DONE &&
      sqlite3_errcode(ro.db) != SQLITE_ROW)
    out = sqlite3_errmsg(ro.db);
  sqlite3_finalize(st);
  return out;
}

Database::~Database() {
  // At rest the file is a plain rollback-journal database: one file to copy, readable on read-only
  // media and by any COLMAP. (Switching checkpoints the WAL into it and removes -wal and -shm.)
  if (db_) {
    if (mode_ != Mode::ReadOnly) sqlite3_exec(db_, "PRAGMA journal_mode=DELETE;", nullptr, nullptr, nullptr);
    sqlite3_close(db_);
  }
}

void Database::exec(const std::string& sql) const {
  char* err = nullptr;
  if (sqlite3_exec(db_, sql.c_str(), nullptr, nullptr, &err) != SQLITE_OK) {
    std::string msg = err ? err : "unknown error";
    sqlite3_free(err);
    if (sqlite3_errcode(db_) == SQLITE_FULL) throwWriteFailure(path_, path_, ENOSPC);
    throw Error(path_, "SQL failed: " + msg);
  }
}

void Database::begin() { exec("BEGIN IMMEDIATE TRANSACTION;"); }
void Database::commit() { exec("COMMIT;"); }
void Database::rollback() {
  if (!sqlite3_get_autocommit(db_)) exec("ROLLBACK;");
}

void Database::clearAll() {
  exec("DELETE FROM two_view_geometries; DELETE FROM matches; DELETE FROM descriptors; DELETE FROM keypoints;"
       "DELETE FROM parallax_keypoint_colours; DELETE FROM images; DELETE FROM cameras; DELETE FROM sqlite_sequence;");
}
void Database::clearFeatures() {
  exec("DELETE FROM two_view_geometries; DELETE FROM matches; DELETE FROM descriptors; DELETE FROM keypoints;"
       "DELETE FROM parallax_keypoint_colours;");
}
void Database::clearKeypointColours() { exec("DELETE FROM parallax_keypoint_colours;"); }
void Database::clearMatches() { exec("DELETE FROM two_view_geometries; DELETE FROM matches;"); }

int Database::addCamera(const Camera& c) {
  Stmt st(db_, "INSERT INTO cameras(model, width, height, params, prior_focal_length) VALUES(?,?,?,?,?);", path_);
  Camera colmap = c;
  colmap.shiftPrincipalPoint(kColmapPixelShift);
  const std::vector<double>& p = colmap.params;
  st.bindInt(1, static_cast<int>(c.model));
  st.bindInt(2, c.width);
  st.bindInt(3, c.height);
  st.bindBlob(4, p.data(), p.size() * sizeof(double));
  st.bindInt(5, c.has_prior_focal ? 1 : 0);
  st.step();
  return static_cast<int>(sqlite3_last_insert_rowid(db_));
}

std::map<int, Camera> Database::readCameras() const {
  std::map<int, Camera> out;
  Stmt st(db_, "SELECT camera_id, model, width, height, params, prior_focal_length FROM cameras;", path_);
  while (st.step()) {
    Camera c;
    c.camera_id = static_cast<int>(st.colInt(0));
    // COLMAP numbers more models than Parallax has (fisheye, full OpenCV, ...): refused by number.
    const int64_t model = st.colInt(1);
    if (model < 0 || model > static_cast<int>(CameraModel::OpenCV))
      throw Error(path_, "camera " + std::to_string(c.camera_id) + " uses camera model number " + std::to_string(model) +
                             ", which Parallax does not know (it reads 0 SIMPLE_PINHOLE, 1 PINHOLE, 2 SIMPLE_RADIAL, 3 RADIAL, 4 OPENCV)");
    c.model = static_cast<CameraModel>(model);
    c.width = static_cast<int>(st.colInt(2));
    c.height = static_cast<int>(st.colInt(3));
    c.params = st.colBlob<double>(4);
    c.has_prior_focal = st.colInt(5) != 0;
    if (static_cast<int>(c.params.size()) != cameraModelParamCount(c.model))
      throw Error(path_, "camera " + std::to_string(c.camera_id) + " has a parameter count that does not fit its model");
    c.shiftPrincipalPoint(-kColmapPixelShift);
    out[c.camera_id] = c;
  }
  return out;
}

int Database::addImage(const std::string& name, int camera_id) {
  Stmt st(db_, "INSERT INTO images(name, camera_id) VALUES(?,?);", path_);
  st.bindText(1, name);
  st.bindInt(2, camera_id);
  st.step();
  return static_cast<int>(sqlite3_last_insert_rowid(db_));
}

std::vector<DbImage> Database::readImages() const {
  std::vector<DbImage> out;
  Stmt st(db_, "SELECT image_id, name, camera_id FROM images ORDER BY image_id;", path_);
  while (st.step()) out.push_back({static_cast<int>(st.colInt(0)), st.colText(1), static_cast<int>(st.colInt(2))});
  return out;
}

void Database::writeKeypoints(int image_id, const std::vector<Keypoint>& kps) {
  std::vector<float> data(4 * kps.size());
  for (size_t i = 0; i < kps.size(); ++i) {
    data[4 * i] = kps[i].x + static_cast<float>(kColmapPixelShift);
    data[4 * i + 1] = kps[i].y + static_cast<float>(kColmapPixelShift);
    data[4 * i + 2] = kps[i].scale;
    data[4 * i + 3] = kps[i].orientation;
  }
  Stmt st(db_, "INSERT OR REPLACE INTO keypoints(image_id, rows, cols, data) VALUES(?,?,?,?);", path_);
  st.bindInt(1, image_id);
  st.bindInt(2, static_cast<int64_t>(kps.size()));
  st.bindInt(3, 4);
  st.bindBlob(4, data.data(), data.size() * sizeof(float));
  st.step();
}

std::vector<Keypoint> Database::readKeypoints(int image_id) const {
  Stmt st(db_, "SELECT rows, cols, data FROM keypoints WHERE image_id = ?;", path_);
  st.bindInt(1, image_id);
  std::vector<Keypoint> out;
  if (!st.step()) return out;
  const int rows = static_cast<int>(st.colInt(0)), cols = static_cast<int>(st.colInt(1));
  auto data = st.colBlob<float>(2);
  if (static_cast<int>(data.size()) != rows * cols || cols < 2) throw Error(path_, "keypoints of image " + std::to_string(image_id) + " are damaged");
  out.resize(rows);
  for (int i = 0; i < rows; ++i) {
    out[i].x = data[i * cols] - static_cast<float>(kColmapPixelShift);
    out[i].y = data[i * cols + 1] - static_cast<float>(kColmapPixelShift);
    if (cols >= 4) { out[i].scale = data[i * cols + 2]; out[i].orientation = data[i * cols + 3]; }
  }
  return out;
}

void Database::writeDescriptors(int image_id, const cv::Mat& desc) {
  CV_Assert(desc.type() == CV_8U && (desc.empty() || desc.cols == 128) && desc.isContinuous());
  Stmt st(db_, "INSERT OR REPLACE INTO descriptors(image_id, rows, cols, data) VALUES(?,?,?,?);", path_);
  st.bindInt(1, image_id);
  st.bindInt(2, desc.rows);
  st.bindInt(3, 128);
  st.bindBlob(4, desc.data, desc.total());
  st.step();
}

cv::Mat Database::readDescriptors(int image_id) const {
  Stmt st(db_, "SELECT rows, cols, data FROM descriptors WHERE image_id = ?;", path_);
  st.bindInt(1, image_id);
  if (!st.step()) return cv::Mat(0, 128, CV_8U);
  const int rows = static_cast<int>(st.colInt(0)), cols = static_cast<int>(st.colInt(1));
  auto data = st.colBlob<uint8_t>(2);
  if (static_cast<int>(data.size()) != rows * cols) throw Error(path_, "descriptors of image " + std::to_string(image_id) + " are damaged");
  cv::Mat m(rows, cols, CV_8U);
  if (!data.empty()) std::memcpy(m.data, data.data(), data.size());
  return m;
}

void Database::writeKeypointColours(int image_id, const std::vector<KeypointColour>& colours) {
  static_assert(sizeof(KeypointColour) == 4, "stored as 4 bytes a keypoint");
  Stmt st(db_, "INSERT OR REPLACE INTO parallax_keypoint_colours(image_id, rows, data) VALUES(?,?,?);", path_);
  st.bindInt(1, image_id);
  st.bindInt(2, static_cast<int64_t>(colours.size()));
  st.bindBlob(3, colours.data(), colours.size() * sizeof(KeypointColour));
  st.step();
}

std::vector<KeypointColour> Database::readKeypointColours(int image_id) const {
  if (!has_colours_) return {};
  Stmt st(db_, "SELECT rows, data FROM parallax_keypoint_colours WHERE image_id = ?;", path_);
  st.bindInt(1, image_id);
  if (!st.step()) return {};
  const auto rows = static_cast<size_t>(st.colInt(0));
  auto data = st.colBlob<KeypointColour>(1);
  if (data.size() != rows) throw Error(path_, "keypoint colours of image " + std::to_string(image_id) + " are damaged");
  return data;
}

bool Database::hasTable(const std::string& table) const {
  Stmt st(db_, "SELECT 1 FROM sqlite_master WHERE type = 'table' AND name = ?;", path_);
  st.bindText(1, table);
  return st.step();
}

void Database::writeMatches(int id1, int id2, const std::vector<FeatureMatch>& matches) {
  const auto flat = flattenMatches(matches, id1 > id2);
  Stmt st(db_, "INSERT OR REPLACE INTO matches(pair_id, rows, cols, data) VALUES(?,?,?,?);", path_);
  st.bindInt(1, static_cast<int64_t>(pairId(id1, id2)));
  st.bindInt(2, static_cast<int64_t>(matches.size()));
  st.bindInt(3, 2);
  st.bindBlob(4, flat.data(), flat.size() * sizeof(uint32_t));
  st.step();
}

std::map<std::pair<int, int>, std::vector<FeatureMatch>> Database::readAllMatches() const {
  std::map<std::pair<int, int>, std::vector<FeatureMatch>> out;
  Stmt st(db_, "SELECT pair_id, data FROM matches;", path_);
  while (st.step()) out[pairIdToImages(st.colInt(0))] = unflatten(st.colBlob<uint32_t>(1));
  return out;
}

void Database::writeTwoViewGeometry(int id1, int id2, const TwoViewGeometry& g) {
  const auto flat = flattenMatches(g.inliers, id1 > id2);
  Stmt st(db_, "INSERT OR REPLACE INTO two_view_geometries(pair_id, rows, cols, data, config, F, E, H, qvec, tvec) "
               "VALUES(?,?,?,?,?,?,?,?,?,?);", path_);
  st.bindInt(1, static_cast<int64_t>(pairId(id1, id2)));
  st.bindInt(2, static_cast<int64_t>(g.inliers.size()));
  st.bindInt(3, 2);
  st.bindBlob(4, flat.data(), flat.size() * sizeof(uint32_t));
  st.bindInt(5, static_cast<int>(g.config));
  // F and E relate (smaller id -> larger id); transpose when the caller's order is reversed.
  const bool swap = id1 > id2;
  bindMatrix(st, 6, swap ? Eigen::Matrix3d(g.F.transpose()) : g.F);
  bindMatrix(st, 7, swap ? Eigen::Matrix3d(g.E.transpose()) : g.E);
  Eigen::Matrix3d H = g.H;
  if (swap && std::abs(H.determinant()) > 1e-12) H = H.inverse().eval();
  bindMatrix(st, 8, H);
  const double q[4] = {1, 0, 0, 0}, t[3] = {0, 0, 0};
  st.bindBlob(9, q, sizeof(q));
  st.bindBlob(10, t, sizeof(t));
  st.step();
}

std::map<std::pair<int, int>, TwoViewGeometry> Database::readAllTwoViewGeometries() const {
  std::map<std::pair<int, int>, TwoViewGeometry> out;
  Stmt st(db_, "SELECT pair_id, data, config, F, E, H FROM two_view_geometries;", path_);
  while (st.step()) {
    TwoViewGeometry g;
    g.inliers = unflatten(st.colBlob<uint32_t>(1));
    g.config = static_cast<TwoViewConfig>(st.colInt(2));
    g.F = blobMatrix(st, 3);
    g.E = blobMatrix(st, 4);
    g.H = blobMatrix(st, 5);
    out[pairIdToImages(st.colInt(0))] = std::move(g);
  }
  return out;
}

int Database::countRows(const std::string& table) const {
  Stmt st(db_, "SELECT COUNT(*) FROM " + table + ";", path_);
  st.step();
  return static_cast<int>(st.colInt(0));
}

namespace {
// A database file and its journals, the file first.
void removeDatabaseFiles(const std::filesystem::path& path) {
  for (const char* suffix : {"", "-journal", "-wal", "-shm"}) {
    std::error_code ec;
    std::filesystem::remove(path.string() + suffix, ec);
  }
}
}  // namespace

void writeDatabaseAtomic(const std::filesystem::path& path, const std::function<void(Database&)>& fill) {
  const std::filesystem::path tmp = tempPathFor(path);
  try {
    Database db(tmp, Database::Mode::Scratch);
    db.begin();
    fill(db);
    db.commit();
  } catch (...) {
    removeDatabaseFiles(tmp);
    throw;
  }
  replaceDatabaseFile(tmp, path);
}

void replaceDatabaseFile(const std::filesystem::path& tmp, const std::filesystem::path& path) {
  // SQLite finds a journal by the database's name and plays a hot one back into whatever file bears
  // it: the old file's journals must not outlive it. The old file goes first, so that a crash before
  // the rename leaves no database (its stage runs again), never one whose journal was taken away.
  removeDatabaseFiles(path);
  commitAtomic(tmp, path);
}

}  // namespace parallax
