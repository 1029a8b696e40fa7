#include <gtest/gtest.h>

#include <sqlite3.h>

#include "base/error.h"
#include "io/database.h"
#include "support/test_support.h"

using namespace parallax;
using namespace parallax::test;

TEST(Database, PairIdFollowsColmap) {
  EXPECT_EQ(pairId(1, 2), 2147483647ULL * 1 + 2);
  EXPECT_EQ(pairId(5, 3), pairId(3, 5));
  EXPECT_EQ(pairIdToImages(pairId(7, 42)), std::make_pair(7, 42));
}

TEST(Database, RoundTripWithColmapPixelConvention) {
  TempDir dir("db");
  {
    Database db(dir / "database.db");
    db.begin();
    Camera c = Camera::makeRadial(640, 480, 700);
    c.has_prior_focal = true;
    const int cam = db.addCamera(c);
    const int a = db.addImage("a.jpg", cam), b = db.addImage("b.jpg", cam);
    db.writeKeypoints(a, {{10.f, 20.f, 2.f, 0.5f}, {30.f, 40.f, 1.f, 0.f}});
    db.writeKeypoints(b, {{11.f, 21.f, 2.f, 0.5f}});
    cv::Mat d(2, 128, CV_8U, cv::Scalar(7));
    db.writeDescriptors(a, d);
    db.writeMatches(b, a, {{0, 1}});  // reversed order on purpose
    TwoViewGeometry g;
    g.config = TwoViewConfig::Uncalibrated;
    g.inliers = {{0, 1}};
    g.F = Eigen::Matrix3d::Identity();
    db.writeTwoViewGeometry(b, a, g);
    db.commit();
  }
  Database db(dir / "database.db");
  const auto cams = db.readCameras();
  ASSERT_EQ(cams.size(), 1u);
  EXPECT_DOUBLE_EQ(cams.begin()->second.cx(), 319.5);
  EXPECT_TRUE(cams.begin()->second.has_prior_focal);
  const auto kps = db.readKeypoints(1);
  ASSERT_EQ(kps.size(), 2u);
  EXPECT_FLOAT_EQ(kps[1].x, 30.f);
  EXPECT_EQ(db.readDescriptors(1).rows, 2);
  const auto m = db.readAllMatches();
  // Stored smaller id first: (a=1 feature 1, b=2 feature 0).
  ASSERT_EQ(m.at({1, 2}).size(), 1u);
  EXPECT_EQ(m.at({1, 2})[0], FeatureMatch(1, 0));
  const auto g = db.readAllTwoViewGeometries();
  EXPECT_EQ(g.at({1, 2}).config, TwoViewConfig::Uncalibrated);
  EXPECT_EQ(g.at({1, 2}).inliers[0], FeatureMatch(1, 0));
  EXPECT_EQ(db.countRows("images"), 2);
}

// Keypoint colours live in a table of Parallax's own: stored and read back byte for byte, gone with
// the features, and simply absent (no error) in a database that never had the table (COLMAP's own).
TEST(Database, KeypointColoursRoundTripAndAbsentInColmapsDatabase) {
  TempDir dir("db_colours");
  const fs::path path = dir / "database.db";
  {
    Database db(path);
    const int cam = db.addCamera(Camera::makeRadial(640, 480, 700));
    const int a = db.addImage("a.jpg", cam);
    db.writeKeypoints(a, {{10.f, 20.f, 2.f, 0.5f}, {639.5f, 40.f, 1.f, 0.f}});
    db.writeKeypointColours(a, {{200, 100, 50, 1}, {0, 0, 0, 0}});
  }
  {
    Database db(path, Database::Mode::ReadOnly);
    const auto c = db.readKeypointColours(1);
    ASSERT_EQ(c.size(), 2u);
    EXPECT_EQ(c[0].r, 200);
    EXPECT_EQ(c[0].g, 100);
    EXPECT_EQ(c[0].b, 50);
    EXPECT_EQ(c[0].valid, 1);
    EXPECT_EQ(c[1].valid, 0);
    EXPECT_TRUE(db.readKeypointColours(2).empty());  // no such image
  }
  {
    Database db(path);
    db.clearFeatures();
    EXPECT_TRUE(db.readKeypointColours(1).empty());
    db.writeKeypointColours(1, {{1, 2, 3, 1}});
  }
  sqlite3* raw = nullptr;
  ASSERT_EQ(sqlite3_open(path.string().c_str(), &raw), SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(raw, "DROP TABLE parallax_keypoint_colours;", nullptr, nullptr, nullptr), SQLITE_OK);
  sqlite3_close(raw);
  const Database db(path, Database::Mode::ReadOnly);
  EXPECT_TRUE(db.readKeypointColours(1).empty());
}

TEST(Database, RollbackLeavesDataUntouched) {
  TempDir dir("dbrb");
  Database db(dir / "database.db");
  const int cam = db.addCamera(Camera::makeRadial(100, 100, 100));
  const int a = db.addImage("a.png", cam);
  db.writeKeypoints(a, {{1.f, 2.f, 1.f, 0.f}});
  db.begin();
  db.clearFeatures();
  db.writeKeypoints(a, {});
  db.rollback();
  EXPECT_EQ(db.readKeypoints(a).size(), 1u);
}

// A camera model number Parallax does not have (COLMAP's fisheye models, or a damaged row) is
// refused by number before its parameters are touched (fuzz_database: model 99 with no parameters).
TEST(Database, UnknownCameraModelIsRefusedByNumber) {
  TempDir dir("db_model");
  {
    Database db(dir / "database.db");
    db.begin();
    db.addCamera(Camera::makeRadial(640, 480, 700));
    db.commit();
  }
  sqlite3* raw = nullptr;
  ASSERT_EQ(sqlite3_open((dir / "database.db").c_str(), &raw), SQLITE_OK);
  EXPECT_EQ(sqlite3_exec(raw, "UPDATE cameras SET model = 99, params = x'';", nullptr, nullptr, nullptr), SQLITE_OK);
  sqlite3_close(raw);
  Database db(dir / "database.db");
  try {
    db.readCameras();
    FAIL() << "a camera of model 99 was read";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("camera 1 uses camera model number 99, which Parallax does not know"), std::string::npos) << e.what();
  }
}

namespace {
// A rollback journal as a writer killed mid-transaction leaves it beside `path`: a transaction on the
// database in rollback mode, its journal copied while open, the transaction rolled back, the copy put
// back (synchronous=OFF so that the journal says "as many pages as the file holds" and is replayed).
void leaveHotJournal(const std::filesystem::path& path) {
  sqlite3* raw = nullptr;
  ASSERT_EQ(sqlite3_open(path.c_str(), &raw), SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(raw, "PRAGMA journal_mode=DELETE; PRAGMA synchronous=OFF; PRAGMA cache_size=1; BEGIN;"
                              "UPDATE images SET name = name || '-renamed'; DELETE FROM cameras;",
                         nullptr, nullptr, nullptr),
            SQLITE_OK);
  const std::string journal = path.string() + "-journal";
  ASSERT_TRUE(std::filesystem::exists(journal));
  std::filesystem::copy_file(journal, journal + ".kept");
  sqlite3_exec(raw, "ROLLBACK;", nullptr, nullptr, nullptr);
  sqlite3_close(raw);
  std::filesystem::rename(journal + ".kept", journal);
}
}  // namespace

// A database written whole over one whose writer was killed: the old file's leftover journal (hot:
// SQLite would play it back into whatever file bears its name) goes with the old file, and the new
// database reads back intact, with its own rows.
TEST(Database, NewFileIsNotRolledBackByTheOldOnesJournal) {
  TempDir dir("db_hot");
  const auto path = dir / "database.db";
  writeDatabaseAtomic(path, [](Database& db) {
    const int cam = db.addCamera(Camera::makeRadial(640, 480, 700));
    for (int i = 0; i < 200; ++i) db.addImage("old-" + std::to_string(i) + ".jpg", cam);
  });
  leaveHotJournal(path);
  writeDatabaseAtomic(path, [](Database& db) {
    const int cam = db.addCamera(Camera::makeRadial(320, 240, 300));
    db.addImage("new.jpg", cam);
  });
  EXPECT_EQ(Database::integrityProblem(path), "");
  Database db(path);
  const auto images = db.readImages();
  ASSERT_EQ(images.size(), 1u);
  EXPECT_EQ(images[0].name, "new.jpg");
  EXPECT_EQ(db.readCameras().size(), 1u);
}
