// The CLI's everyday form, its generated flags, exit codes, and COLMAP reading our database.
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <thread>

#include "base/atomic_file.h"
#include "eval/synthetic_scene.h"
#include "support/test_support.h"

using namespace parallax;
using namespace parallax::test;

TEST(Cli, VersionHelpAndUsageErrors) {
  std::string out;
  EXPECT_EQ(runCommand(cliPath() + " --version", &out), 0);
  EXPECT_NE(out.find("parallax-cli 0."), std::string::npos);
  EXPECT_EQ(runCommand(cliPath() + " run --help", &out), 0);
  // Flags and their help are generated from the stage schemas.
  EXPECT_NE(out.find("--features.max_features"), std::string::npos);
  EXPECT_NE(out.find("--sfm.refine_distortion"), std::string::npos);
  EXPECT_NE(out.find("most features kept per image"), std::string::npos);
  EXPECT_EQ(runCommand(cliPath() + " no-such-command", &out), 2);
  TempDir dir("cliusage");
  fs::create_directories(dir / "imgs");
  EXPECT_EQ(runCommand(cliPath() + " run --images " + (dir / "imgs").string() + " --project " + (dir / "p").string() +
                           " --features.max_features lots", &out), 2);
  EXPECT_NE(out.find("--features.max_features"), std::string::npos) << out;
  EXPECT_NE(out.find("not a whole number"), std::string::npos) << out;
}

// OpenMP's idle threads must sleep, not spin (base/openmp_wait.h): started without the variable, the
// OpenMP runtime in the CLI starts PASSIVE (libgomp prints what it read under OMP_DISPLAY_ENV), in one
// start (the runtime prints once per start: no second exec); a user's own policy is kept.
TEST(Cli, OpenMpThreadsSleepFromTheFirstStart) {
  TempDir dir("cliomp");
  std::string out;
  ASSERT_EQ(runCommand("env -u OMP_WAIT_POLICY OMP_DISPLAY_ENV=true " + cliPath() + " sample " + (dir / "s").string() +
                           " --views 12 2>&1", &out), 0) << out;
  EXPECT_NE(out.find("OMP_WAIT_POLICY = 'PASSIVE'"), std::string::npos) << out;
  size_t starts = 0;
  for (size_t at = out.find("OPENMP DISPLAY ENVIRONMENT BEGIN"); at != std::string::npos;
       at = out.find("OPENMP DISPLAY ENVIRONMENT BEGIN", at + 1))
    ++starts;
  EXPECT_EQ(starts, 1u) << out;
  EXPECT_TRUE(fs::exists(dir / "s" / "images" / "view_011.png"));
  ASSERT_EQ(runCommand("OMP_WAIT_POLICY=active OMP_DISPLAY_ENV=true " + cliPath() + " --help 2>&1", &out), 0) << out;
  EXPECT_NE(out.find("OMP_WAIT_POLICY = 'ACTIVE'"), std::string::npos) << out;
}

TEST(Cli, RunEverydayFormWithPresetAndOverrides) {
  TempDir dir("clirun");
  SampleOptions opt;
  opt.views = 12;
  writeSyntheticSample(dir / "scene", opt, Progress());
  const fs::path proj = dir / "p";
  std::string out;
  ASSERT_EQ(runCommand(cliPath() + " run --images " + (dir / "scene" / "images").string() + " --project " + proj.string() +
                           " --preset fast --features.max_features 3000 --match.ratio 0.75", &out), 0) << out;
  EXPECT_NE(out.find("Sparse model: " + (proj / "sparse").string()), std::string::npos) << out;
  for (const char* f : {"cameras.txt", "images.txt", "points3D.txt", "summary.json"}) EXPECT_TRUE(fs::exists(proj / "sparse" / f));
  const auto j = nlohmann::json::parse(readTextFile(proj / "project.json"));
  EXPECT_EQ(j["preset"], "fast");
  EXPECT_EQ(j["stages"]["features"]["params"]["max_features"], 3000);
  EXPECT_EQ(j["stages"]["features"]["used_params"]["max_features"], 3000);
  EXPECT_EQ(j["stages"]["features"]["used_params"]["max_image_size"], 1400);  // the fast preset's value
  const auto s = nlohmann::json::parse(readTextFile(proj / "sparse" / "summary.json"));
  EXPECT_EQ(s["registered"], 12);
  // `run` goes from photos to the exported model.
  for (const char* f : {"model.ply", "model.obj", "model.mtl", "model.glb", "texture_0.png", "sparse_cloud_blender.ply",
                        "dense_cloud_blender.ply", "summary.json"})
    EXPECT_TRUE(fs::exists(proj / "export" / f)) << f;
  EXPECT_NE(out.find("Model: " + (proj / "export").string()), std::string::npos) << out;
  // Blender shows the sparse cloud's points in their colours (as tiny triangles; see NOTES.md).
  if (runCommand("command -v blender >/dev/null") == 0) {
    std::string b;
    ASSERT_EQ(runCommand("blender -b --python " + std::string(PARALLAX_SOURCE_DIR) + "/tests/clients/blender_counts.py -- " +
                             (proj / "export" / "sparse_cloud_blender.ply").string(), &b), 0) << b;
    EXPECT_NE(b.find("\"colours\": true"), std::string::npos) << b;
    EXPECT_NE(b.find("\"faces\": " + std::to_string(s["points"].get<int>())), std::string::npos) << b;
  } else if (inCI()) {
    FAIL() << "blender missing in CI (packaging/install-deps.sh installs it)";
  }
  // A second run finds everything up to date.
  ASSERT_EQ(runCommand(cliPath() + " run --project " + proj.string(), &out), 0) << out;
  EXPECT_NE(out.find("sfm       up to date"), std::string::npos) << out;
  // eval-poses against the renderer's cameras.
  ASSERT_EQ(runCommand(cliPath() + " eval-poses " + proj.string() + " --gt " + (dir / "scene" / "gt").string() +
                           " --gt-format colmap --json " + (dir / "ev.json").string(), &out), 0) << out;
  const auto ev = nlohmann::json::parse(readTextFile(dir / "ev.json"));
  EXPECT_EQ(ev["registered"], 12);
  EXPECT_LT(ev["rotation_mean_deg"].get<double>(), 0.2);
  // Exports.
  for (const std::string fmt : {"ply", "nvm", "bundler"}) {
    const fs::path target = dir / ("export." + fmt);
    EXPECT_EQ(runCommand(cliPath() + " export-sparse " + proj.string() + " --format " + fmt + " --out " + target.string(), &out), 0) << out;
    EXPECT_GT(fs::file_size(target), 100u) << fmt;
  }
  // COLMAP itself reads our database.db (where it is installed).
  if (runCommand("command -v colmap") == 0) {
    fs::create_directories(dir / "colmap_sparse");
    const int rc = runCommand("QT_QPA_PLATFORM=offscreen colmap mapper --database_path " + (proj / "database.db").string() +
                                  " --image_path " + (dir / "scene" / "images").string() + " --output_path " +
                                  (dir / "colmap_sparse").string() +
                                  // COLMAP's default initial pair needs 100 inliers; 12 small views have fewer.
                                  " --Mapper.init_min_num_inliers 30 --Mapper.init_min_tri_angle 8 --Mapper.min_model_size 3", &out);
    EXPECT_EQ(rc, 0) << out;
    EXPECT_TRUE(fs::exists(dir / "colmap_sparse" / "0" / "images.bin")) << out;
  } else {
    std::cout << "[   NOTE   ] colmap not installed: skipped the colmap-mapper-reads-our-database check\n";
  }
  // Ctrl-C (SIGINT) during the features stage (~1 s here): exit 130, and the project file, the
  // database and the model are as they were; the next run finds everything up to date.
  const std::string json_before = readTextFile(proj / "project.json");
  const std::string model_before = readTextFile(proj / "sparse" / "images.txt");
  const auto db_before = fs::file_size(proj / "database.db");
  // SIGINT once the stage has reported progress (a fixed delay raced with program start-up on a
  // busy machine: the signal came before the handler was installed).
  const fs::path log = dir / "interrupted.log";
  const std::string script = cliPath() + " features " + proj.string() + " --force > " + log.string() + " 2>&1 & pid=$!; "
                             "for i in $(seq 1 3000); do grep -q \"features:\" " + log.string() + " && break; sleep 0.01; done; "
                             "kill -INT $pid; wait $pid; exit $?";
  const int rc = runCommand("sh -c '" + script + "'");
  out = readTextFile(log);
  EXPECT_EQ(rc, 130) << out;
  EXPECT_NE(out.find("cancelled"), std::string::npos) << out;
  EXPECT_EQ(readTextFile(proj / "project.json"), json_before);
  EXPECT_EQ(readTextFile(proj / "sparse" / "images.txt"), model_before);
  EXPECT_EQ(fs::file_size(proj / "database.db"), db_before);
  EXPECT_EQ(runCommand(cliPath() + " run --project " + proj.string() + " -q", &out), 0) << out;
}
