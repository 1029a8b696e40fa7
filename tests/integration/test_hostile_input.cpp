// Hostile inputs and scarce resources, each through parallax-cli as a user meets them: a clear
// message naming the file and the problem, exit 1 where nothing can be made, no crash, and the
// project as it was. (A 30000 x 30000 PNG, damaged EXIF, 16-bit / grey / CMYK / alpha photos, paths
// with spaces and non-ASCII letters, 1000 tiny unrelated photos, a project.json from a newer version
// or hand-edited, a database from another COLMAP version, symbolic links that loop, a full disk, a
// read-only folder, a memory limit.)
#include <gtest/gtest.h>

#include <jpeglib.h>
#include <sqlite3.h>
#include <fcntl.h>
#include <sys/mount.h>
#include <unistd.h>
#include <zlib.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <random>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "base/atomic_file.h"
#include "base/file_digest.h"
#include "eval/synthetic_scene.h"
#include "support/test_support.h"

using namespace parallax;
using namespace parallax::test;

namespace {

void putU32(std::string& s, uint32_t v) {
  for (int i = 3; i >= 0; --i) s += static_cast<char>((v >> (8 * i)) & 0xff);
}
void pngChunk(std::ofstream& out, const char* type, const std::string& data) {
  std::string c;
  putU32(c, static_cast<uint32_t>(data.size()));
  c += type;
  c += data;
  uLong crc = crc32(0, reinterpret_cast<const Bytef*>(c.data() + 4), static_cast<uInt>(c.size() - 4));
  putU32(c, static_cast<uint32_t>(crc));
  out.write(c.data(), static_cast<std::streamsize>(c.size()));
}

// A valid greyscale PNG of w x h black pixels, written row by row (it is small: zeros compress).
void writeHugePng(const fs::path& path, uint32_t w, uint32_t h) {
  std::ofstream out(path, std::ios::binary);
  out.write("\x89PNG\r\n\x1a\n", 8);
  std::string ihdr;
  putU32(ihdr, w);
  putU32(ihdr, h);
  ihdr += std::string("\x08\x00\x00\x00\x00", 5);  // 8-bit grey, deflate, no filter, no interlace
  pngChunk(out, "IHDR", ihdr);
  z_stream zs{};
  deflateInit(&zs, 1);
  std::vector<unsigned char> row(w + 1, 0), buf(1 << 20);
  std::string idat;
  for (uint32_t y = 0; y <= h; ++y) {
    const bool last = y == h;
    zs.next_in = last ? nullptr : row.data();
    zs.avail_in = last ? 0 : static_cast<uInt>(row.size());
    do {
      zs.next_out = buf.data();
      zs.avail_out = static_cast<uInt>(buf.size());
      deflate(&zs, last ? Z_FINISH : Z_NO_FLUSH);
      idat.append(reinterpret_cast<char*>(buf.data()), buf.size() - zs.avail_out);
    } while (zs.avail_out == 0);
  }
  deflateEnd(&zs);
  pngChunk(out, "IDAT", idat);
  pngChunk(out, "IEND", "");
}

// The photo as a CMYK JPEG (as print workflows save them), through libjpeg.
void writeCmykJpeg(const cv::Mat& bgr, const fs::path& path) {
  jpeg_compress_struct c{};
  jpeg_error_mgr err{};
  c.err = jpeg_std_error(&err);
  jpeg_create_compress(&c);
  FILE* f = std::fopen(path.c_str(), "wb");
  jpeg_stdio_dest(&c, f);
  c.image_width = static_cast<JDIMENSION>(bgr.cols);
  c.image_height = static_cast<JDIMENSION>(bgr.rows);
  c.input_components = 4;
  c.in_color_space = JCS_CMYK;
  jpeg_set_defaults(&c);
  jpeg_set_quality(&c, 95, TRUE);
  c.write_Adobe_marker = TRUE;
  jpeg_start_compress(&c, TRUE);
  std::vector<unsigned char> row(4 * bgr.cols);
  while (c.next_scanline < c.image_height) {
    const cv::Vec3b* p = bgr.ptr<cv::Vec3b>(static_cast<int>(c.next_scanline));
    // Adobe's convention, which Photoshop and most print tools write: inverted inks, 255 = none.
    for (int x = 0; x < bgr.cols; ++x) {
      row[4 * x + 0] = p[x][2];
      row[4 * x + 1] = p[x][1];
      row[4 * x + 2] = p[x][0];
      row[4 * x + 3] = 255;
    }
    JSAMPROW r = row.data();
    jpeg_write_scanlines(&c, &r, 1);
  }
  jpeg_finish_compress(&c);
  jpeg_destroy_compress(&c);
  std::fclose(f);
}

// A JPEG whose APP1 Exif block points its first directory far outside the block.
void writeJpegWithBrokenExif(const cv::Mat& bgr, const fs::path& path) {
  std::vector<unsigned char> jpg;
  cv::imencode(".jpg", bgr, jpg);
  std::string exif("Exif\0\0", 6);
  exif += std::string("II*\0", 4);
  exif += std::string("\xf0\xff\xff\x7f", 4);  // IFD0 offset: 2 GB into a 100-byte block
  exif += std::string(86, '\xab');
  const size_t len = exif.size() + 2;
  std::string app1 = {'\xff', '\xe1', static_cast<char>(len >> 8), static_cast<char>(len & 0xff)};
  app1 += exif;
  std::ofstream out(path, std::ios::binary);
  out.write(reinterpret_cast<const char*>(jpg.data()), 2);  // SOI
  out.write(app1.data(), static_cast<std::streamsize>(app1.size()));
  out.write(reinterpret_cast<const char*>(jpg.data()) + 2, static_cast<std::streamsize>(jpg.size() - 2));
}

int runCli(const std::string& args, std::string* out) { return runCommand(cliPath() + " " + args, out); }
std::string q(const fs::path& p) { return "'" + p.string() + "'"; }

class HostileInput : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir("hostile");
    SampleOptions opt;
    opt.views = 12;
    writeSyntheticSample(dir_->path() / "scene", opt, Progress());
    images_ = dir_->path() / "scene" / "images";
    reference_ = dir_->path() / "reference";
    std::string out;
    ASSERT_EQ(runCli("run --project " + q(reference_) + " --images " + q(images_) + " --until sfm -q", &out), 0) << out;
  }
  static void TearDownTestSuite() { delete dir_; }
  static fs::path copyOfReference(const std::string& name) {
    const fs::path p = dir_->path() / name;
    fs::remove_all(p);
    fs::copy(reference_, p, fs::copy_options::recursive);
    return p;
  }
  static std::vector<fs::path> sampleImages() {
    std::vector<fs::path> v;
    for (const auto& e : fs::directory_iterator(images_)) v.push_back(e.path());
    std::sort(v.begin(), v.end());
    return v;
  }
  static TempDir* dir_;
  static fs::path images_, reference_;
};
TempDir* HostileInput::dir_ = nullptr;
fs::path HostileInput::images_, HostileInput::reference_;

// AddressSanitizer maps terabytes of shadow memory up front: no address-space limit can apply.
#if defined(__SANITIZE_ADDRESS__)
constexpr bool kAddressSanitizer = true;
#else
constexpr bool kAddressSanitizer = false;
#endif
#define SKIP_UNDER_ASAN() \
  if (kAddressSanitizer) GTEST_SKIP() << "under AddressSanitizer, whose shadow memory no ulimit -v can hold"

}  // namespace

TEST_F(HostileInput, HugePngIsRefusedByItsSizeWithoutDecoding) {
  SKIP_UNDER_ASAN();
  const fs::path imgs = dir_->path() / "huge";
  fs::create_directories(imgs);
  for (const auto& f : sampleImages()) fs::copy_file(f, imgs / f.filename());
  writeHugePng(imgs / "huge.png", 30000, 30000);
  ASSERT_LT(fs::file_size(imgs / "huge.png"), 8u << 20);
  std::string out;
  // Decoded, it would take 0.9 GB as grey and 2.7 GB as colour: under a 2 GB address-space limit
  // only the refusal by size gets through.
  EXPECT_EQ(runCommand("ulimit -v 2000000; " + cliPath() + " import " + q(dir_->path() / "huge-project") + " --images " + q(imgs), &out), 0)
      << out;
  EXPECT_NE(out.find("huge.png: image is 30000 x 30000 pixels (900 megapixels); Parallax reads up to 250 megapixels"), std::string::npos)
      << out;
  const Project p = Project::open(dir_->path() / "huge-project");
  EXPECT_EQ(p.usableImages(), 12);
}

TEST_F(HostileInput, DamagedExifAndUnusualPixelFormatsStillReconstruct) {
  const fs::path imgs = dir_->path() / "kinds";
  fs::create_directories(imgs);
  const auto src = sampleImages();
  for (size_t i = 0; i < src.size(); ++i) {
    const cv::Mat bgr = cv::imread(src[i].string(), cv::IMREAD_COLOR);
    const std::string stem = src[i].stem().string();
    switch (i) {
      case 0: {  // 16 bits per channel
        cv::Mat m16;
        bgr.convertTo(m16, CV_16UC3, 257.0);
        cv::imwrite((imgs / (stem + "_16bit.png")).string(), m16);
        break;
      }
      case 1: {  // greyscale
        cv::Mat g;
        cv::cvtColor(bgr, g, cv::COLOR_BGR2GRAY);
        cv::imwrite((imgs / (stem + "_grey.png")).string(), g);
        break;
      }
      case 2: {  // with an alpha channel
        cv::Mat a;
        cv::cvtColor(bgr, a, cv::COLOR_BGR2BGRA);
        cv::imwrite((imgs / (stem + "_alpha.png")).string(), a);
        break;
      }
      case 3: writeCmykJpeg(bgr, imgs / (stem + "_cmyk.jpg")); break;
      case 4: writeJpegWithBrokenExif(bgr, imgs / (stem + "_badexif.jpg")); break;
      default: fs::copy_file(src[i], imgs / src[i].filename());
    }
  }
  std::string out;
  const fs::path proj = dir_->path() / "kinds-project";
  EXPECT_EQ(runCli("run --project " + q(proj) + " --images " + q(imgs) + " --until sfm", &out), 0) << out;
  EXPECT_NE(out.find("view_004_badexif.jpg: the EXIF block is damaged"), std::string::npos) << out;
  const Project p = Project::open(proj);
  EXPECT_EQ(p.usableImages(), 12);
  EXPECT_EQ(p.stages.at("sfm").summary.value("registered", 0), 12) << out;
  // Each unusual photo gave about as many features as a plain one.
  const auto few = p.stages.at("features").summary.value("few_features", nlohmann::json::array());
  EXPECT_TRUE(few.empty()) << few.dump();
}

TEST_F(HostileInput, PathsWithSpacesAndNonAsciiLetters) {
  const fs::path imgs = dir_->path() / "фото с пробелами" / "Ünïcödé images";
  fs::create_directories(imgs);
  for (const auto& f : sampleImages()) fs::copy_file(f, imgs / ("Bild Nr. " + f.filename().string()));
  const fs::path proj = dir_->path() / "Über den Tempel" / "проект 1";
  std::string out;
  EXPECT_EQ(runCli("run --project " + q(proj) + " --images " + q(imgs) + " --until sfm -q", &out), 0) << out;
  const Project p = Project::open(proj);
  EXPECT_EQ(p.stages.at("sfm").summary.value("registered", 0), 12) << out;
  EXPECT_EQ(p.images.front().name, "Bild Nr. view_000.png");
  EXPECT_EQ(runCli("check " + q(proj), &out), 0) << out;
  EXPECT_EQ(runCli("render " + q(proj) + " --out " + q(proj / "Ansicht ä.png") + " --size 320x240", &out), 0) << out;
  EXPECT_GT(fs::file_size(proj / "Ansicht ä.png"), 1000u);
}

TEST_F(HostileInput, ThousandTinyUnrelatedPhotosEndInBoundedTimeWithNoModel) {
  const fs::path imgs = dir_->path() / "tiny";
  fs::create_directories(imgs);
  std::mt19937 rng(7);
  for (int i = 0; i < 1000; ++i) {
    cv::Mat m(24 + static_cast<int>(rng() % 24), 32 + static_cast<int>(rng() % 24), CV_8UC3);
    cv::randu(m, 0, 255);
    cv::GaussianBlur(m, m, cv::Size(3, 3), 0);
    char name[32];
    std::snprintf(name, sizeof name, "tiny_%04d.png", i);
    cv::imwrite((imgs / name).string(), m);
  }
  std::string out;
  const auto t0 = std::chrono::steady_clock::now();
  const int rc = runCli("run --project " + q(dir_->path() / "tiny-project") + " --images " + q(imgs) + " --until sfm -q", &out);
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_EQ(rc, 1) << out;
  EXPECT_NE(out.find("no model"), std::string::npos) << out.substr(0, 2000);
  EXPECT_LT(s, 240.0) << "1000 tiny photos took " << s << " s";
  std::cout << "[ MEASURED ] 1000 tiny unrelated photos: 'no model' after " << s << " s\n";
}

TEST_F(HostileInput, ProjectFileFromANewerVersionDamagedOrWithUnknownKeys) {
  std::string out;
  {
    const fs::path p = copyOfReference("newer");
    auto j = nlohmann::json::parse(readTextFile(p / "project.json"));
    j["format_version"] = 99;
    writeTextAtomic(p / "project.json", j.dump(2));
    const std::string before = readTextFile(p / "project.json");
    EXPECT_EQ(runCli("run --project " + q(p), &out), 1) << out;
    EXPECT_NE(out.find("project.json: written by a newer Parallax (project format 99; this one reads up to 1)"), std::string::npos) << out;
    EXPECT_EQ(readTextFile(p / "project.json"), before);
  }
  {
    const fs::path p = copyOfReference("invalid");
    std::string text = readTextFile(p / "project.json");
    text.resize(text.size() / 2);  // a hand edit that stopped half way
    writeTextAtomic(p / "project.json", text);
    EXPECT_EQ(runCli("sfm " + q(p), &out), 1) << out;
    EXPECT_NE(out.find("project.json: damaged project file"), std::string::npos) << out;
    EXPECT_EQ(runCli("check " + q(p), &out), 1) << out;
    EXPECT_NE(out.find("damaged project file"), std::string::npos) << out;
    EXPECT_EQ(readTextFile(p / "project.json"), text);
  }
  {
    const fs::path p = copyOfReference("wrongtypes");
    auto j = nlohmann::json::parse(readTextFile(p / "project.json"));
    j["images"] = "all of them";
    writeTextAtomic(p / "project.json", j.dump(2));
    EXPECT_EQ(runCli("sfm " + q(p), &out), 1) << out;
    EXPECT_NE(out.find("project.json: damaged project file"), std::string::npos) << out;
  }
  {
    const fs::path p = copyOfReference("unknown");
    auto j = nlohmann::json::parse(readTextFile(p / "project.json"));
    j["my_notes"] = "photographed on a cloudy day";
    writeTextAtomic(p / "project.json", j.dump(2));
    EXPECT_EQ(runCli("run --project " + q(p) + " --until sfm", &out), 0) << out;
    EXPECT_NE(out.find("unknown key(s) 'my_notes' (kept as they are, not used)"), std::string::npos) << out;
    EXPECT_NE(out.find("sfm       up to date (skipped)"), std::string::npos) << out;
    EXPECT_EQ(nlohmann::json::parse(readTextFile(p / "project.json")).value("my_notes", ""), "photographed on a cloudy day");
  }
}

TEST_F(HostileInput, DatabaseFromAnotherColmapVersionOrNotADatabase) {
  std::string out;
  {
    const fs::path p = copyOfReference("otherdb");
    fs::remove(p / "database.db");
    sqlite3* db = nullptr;
    ASSERT_EQ(sqlite3_open((p / "database.db").c_str(), &db), SQLITE_OK);
    // A later COLMAP's layout: rigs and frames, cameras without the focal prior flag.
    ASSERT_EQ(sqlite3_exec(db,
                           "CREATE TABLE rigs (rig_id INTEGER PRIMARY KEY, ref_sensor_id INTEGER, ref_sensor_type INTEGER);"
                           "CREATE TABLE frames (frame_id INTEGER PRIMARY KEY, rig_id INTEGER);"
                           "CREATE TABLE cameras (camera_id INTEGER PRIMARY KEY, model INTEGER, width INTEGER, height INTEGER, params BLOB);"
                           "PRAGMA user_version = 3012;",
                           nullptr, nullptr, nullptr),
              SQLITE_OK);
    sqlite3_close(db);
    EXPECT_EQ(runCli("features " + q(p) + " --force", &out), 1) << out;
    EXPECT_NE(out.find("database.db: made by another COLMAP version: table 'cameras' has no column 'prior_focal_length'"), std::string::npos)
        << out;
    EXPECT_NE(runCli("check " + q(p), &out), 0) << out;
    EXPECT_NE(out.find("database.db was rewritten after this stage finished"), std::string::npos) << out;
  }
  {
    const fs::path p = copyOfReference("notadb");
    writeTextAtomic(p / "database.db", std::string(8192, 'x'));
    EXPECT_EQ(runCli("match " + q(p) + " --force", &out), 1) << out;
    EXPECT_NE(out.find("database.db: SQL failed: file is not a database"), std::string::npos) << out;
    EXPECT_EQ(runCli("check " + q(p), &out), 1) << out;
    EXPECT_NE(out.find("database     damaged: file is not a database"), std::string::npos) << out;
  }
}

TEST_F(HostileInput, SymbolicLinksThatLoop) {
  const fs::path imgs = dir_->path() / "loops";
  fs::create_directories(imgs);
  for (const auto& f : sampleImages()) fs::copy_file(f, imgs / f.filename());
  fs::create_symlink("loop.jpg", imgs / "loop.jpg");  // points at itself
  fs::create_symlink("b.png", imgs / "a.png");
  fs::create_symlink("a.png", imgs / "b.png");
  fs::create_directory_symlink(".", imgs / "again");  // a folder that contains itself
  std::string out;
  const fs::path proj = dir_->path() / "loops-project";
  EXPECT_EQ(runCli("import " + q(proj) + " --images " + q(imgs), &out), 0) << out;
  EXPECT_NE(out.find("loop.jpg: skipped (a symbolic link that loops)"), std::string::npos) << out;
  EXPECT_NE(out.find("a.png: skipped (a symbolic link that loops)"), std::string::npos) << out;
  EXPECT_EQ(Project::open(proj).usableImages(), 12);
  // The image folder itself a loop.
  const fs::path looped = dir_->path() / "looped-folder";
  fs::create_directory_symlink(looped.filename(), looped);
  auto j = nlohmann::json::parse(readTextFile(proj / "project.json"));
  j["image_dir"] = looped.string();
  writeTextAtomic(proj / "project.json", j.dump(2));
  EXPECT_EQ(runCli("import " + q(proj) + " --force", &out), 1) << out;
  EXPECT_NE(out.find("looped-folder: image folder is a symbolic link that loops back on itself"), std::string::npos) << out;
}

namespace {
// A small file system of its own (tmpfs), for a full disk and a read-only folder: needs root.
class ScratchMount {
 public:
  ScratchMount(const fs::path& where, size_t bytes) : where_(where) {
    fs::create_directories(where);
    const std::string opts = "size=" + std::to_string(bytes);
    ok_ = ::getuid() == 0 && ::mount("tmpfs", where.c_str(), "tmpfs", 0, opts.c_str()) == 0;
    if (!ok_) why_ = ::getuid() != 0 ? "not running as root (mount needs it)" : std::string("mount failed: ") + std::strerror(errno);
  }
  ~ScratchMount() {
    if (ok_) ::umount2(where_.c_str(), MNT_DETACH);
  }
  bool remountReadOnly() { return ::mount("tmpfs", where_.c_str(), "tmpfs", MS_REMOUNT | MS_RDONLY, nullptr) == 0; }
  bool ok() const { return ok_; }
  const std::string& why() const { return why_; }

 private:
  fs::path where_;
  bool ok_ = false;
  std::string why_;
};

uintmax_t folderBytes(const fs::path& d) {
  uintmax_t n = 0;
  for (const auto& e : fs::recursive_directory_iterator(d))
    if (e.is_regular_file()) n += e.file_size();
  return n;
}
// The database's rows (its header bytes change whenever a writer opens it, its content must not).
std::string databaseContent(const fs::path& path) {
  sqlite3* db = nullptr;
  std::string all;
  if (sqlite3_open_v2(path.c_str(), &db, SQLITE_OPEN_READONLY, nullptr) == SQLITE_OK) {
    for (const char* t : {"cameras", "images", "keypoints", "descriptors", "matches", "two_view_geometries", "parallax_stamps"}) {
      sqlite3_stmt* st = nullptr;
      if (sqlite3_prepare_v2(db, (std::string("SELECT * FROM ") + t + " ORDER BY 1;").c_str(), -1, &st, nullptr) != SQLITE_OK) {
        all += "<no table>";
        continue;
      }
      while (sqlite3_step(st) == SQLITE_ROW)
        for (int c = 0; c < sqlite3_column_count(st); ++c) {
          const void* b = sqlite3_column_blob(st, c);
          all.append(static_cast<const char*>(b ? b : ""), static_cast<size_t>(sqlite3_column_bytes(st, c)));
        }
      sqlite3_finalize(st);
    }
  }
  sqlite3_close(db);
  return std::to_string(all.size()) + ":" + std::to_string(std::hash<std::string>()(all));
}

std::map<std::string, std::string> snapshot(const fs::path& d) {
  std::map<std::string, std::string> m;
  for (const auto& e : fs::recursive_directory_iterator(d))
    if (e.is_regular_file() && e.path().filename() != ".parallax.lock")
      m[e.path().lexically_relative(d).string()] =
          e.path().filename() == "database.db" ? databaseContent(e.path()) : hashFileContent(e.path());
  return m;
}
}  // namespace

TEST_F(HostileInput, FullDiskDuringAStageLeavesTheProjectAsItWas) {
  const uintmax_t need = folderBytes(reference_);
  ScratchMount mnt(dir_->path() / "small-disk", need + (4u << 20));
  if (!mnt.ok()) GTEST_SKIP() << "no small file system to fill: " << mnt.why();
  const fs::path p = dir_->path() / "small-disk" / "project";
  fs::copy(reference_, p, fs::copy_options::recursive);
  std::string out;
  for (const std::string stage : {"sfm", "features"}) {
    // Fill the disk, leaving less than the stage writes.
    fs::remove(dir_->path() / "small-disk" / "filler");
    {
      const int fd = ::open((dir_->path() / "small-disk" / "filler").c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      ASSERT_GE(fd, 0);
      const std::string block(64 << 10, 'f');
      while (::write(fd, block.data(), block.size()) > 0) {}
      ::close(fd);
    }
    fs::resize_file(dir_->path() / "small-disk" / "filler", fs::file_size(dir_->path() / "small-disk" / "filler") - (256u << 10));
    const auto before = snapshot(p);
    EXPECT_EQ(runCli(stage + " " + q(p) + " --force -q", &out), 1) << stage << "\n" << out;
    EXPECT_NE(out.find("no space left on the disk holding"), std::string::npos) << stage << "\n" << out;
    EXPECT_EQ(snapshot(p), before) << stage << ": the project changed";
    fs::remove(dir_->path() / "small-disk" / "filler");
    EXPECT_EQ(runCli("check " + q(p), &out), 0) << stage << "\n" << out;
  }
}

TEST_F(HostileInput, ReadOnlyProjectFolderIsSaidAndNothingChanges) {
  ScratchMount mnt(dir_->path() / "ro-disk", folderBytes(reference_) + (8u << 20));
  if (!mnt.ok()) GTEST_SKIP() << "no file system to make read-only: " << mnt.why();
  const fs::path p = dir_->path() / "ro-disk" / "project";
  fs::copy(reference_, p, fs::copy_options::recursive);
  ASSERT_TRUE(mnt.remountReadOnly()) << std::strerror(errno);
  const auto before = snapshot(p);
  std::string out;
  EXPECT_EQ(runCli("sfm " + q(p) + " --force", &out), 1) << out;
  EXPECT_NE(out.find(p.string() + ": folder is not writable"), std::string::npos) << out;
  EXPECT_EQ(runCli("check " + q(p), &out), 0) << "reading a read-only project works\n" << out;
  EXPECT_EQ(snapshot(p), before);
}

TEST_F(HostileInput, MemoryLimitTheBalancedPresetCannotMeetSuggestsFast) {
  SKIP_UNDER_ASAN();
  // Large photos; the smallest address-space limit (50 MB steps) under which the fast preset's
  // features fit, then the balanced preset under that same limit.
  const fs::path scene = dir_->path() / "large";
  SampleOptions opt;
  opt.views = 6;
  opt.width = 4000;
  opt.height = 3000;
  opt.focal = 620.0 * 4000 / 640.0;
  writeSyntheticSample(scene, opt, Progress());
  const fs::path base = dir_->path() / "large-project";
  std::string out;
  ASSERT_EQ(runCli("import " + q(base) + " --images " + q(scene / "images") + " -q", &out), 0) << out;
  auto attempt = [&](const std::string& preset, long kb, std::string* o) {
    const fs::path p = dir_->path() / ("large-" + preset);
    fs::remove_all(p);
    fs::copy(base, p, fs::copy_options::recursive);
    return runCommand("ulimit -v " + std::to_string(kb) + "; " + cliPath() + " --threads 2 -q run --project " + q(p) + " --preset " + preset +
                          " --until features",
                      o);
  };
  // Bisection over 50 MB steps between 200 MB and 4 GB (what fits is monotonic in the limit).
  long lo = 4, hi = 80;  // in 50 MB steps: lo does not fit (assumed), hi must
  ASSERT_EQ(attempt("fast", hi * 50000, &out), 0) << "the fast preset did not fit under 4 GB\n" << out;
  while (hi - lo > 1) {
    const long mid = (lo + hi) / 2;
    (attempt("fast", mid * 50000, &out) == 0 ? hi : lo) = mid;
  }
  const long limit = hi * 50000;
  EXPECT_EQ(attempt("balanced", limit, &out), 1) << out;
  EXPECT_NE(out.find("stage 'features': ran out of memory; the balanced preset needs more than this computer (or its limit) gives: "
                     "try the fast preset"),
            std::string::npos)
      << out;
  EXPECT_EQ(out.find("bad_alloc"), std::string::npos) << out;
  const Project p = Project::open(dir_->path() / "large-balanced");
  EXPECT_NE(p.stages.count("features") ? p.stages.at("features").status : "never", "done");
  std::cout << "[ MEASURED ] features on 6 photos of 4000x3000: the fast preset fits in " << limit / 1000
            << " MB of address space, the balanced preset does not\n";
}
