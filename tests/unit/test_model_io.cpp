#include <gtest/gtest.h>

#include <fstream>

#include "io/model_io.h"
#include "support/test_support.h"

using namespace parallax;
using namespace parallax::test;

TEST(ModelIO, ColmapTextRoundTripAndExports) {
  Reconstruction rec;
  Camera c = Camera::makeRadial(640, 480, 600);
  c.camera_id = 1;
  c.params[3] = -0.05;
  rec.cameras[1] = c;
  for (int k = 1; k <= 2; ++k) {
    Image img;
    img.image_id = k;
    img.camera_id = 1;
    img.name = "im" + std::to_string(k) + ".jpg";
    img.registered = true;
    img.t = Eigen::Vector3d(k * 0.1, 0, 0);
    img.points2d = {{100, 120}, {200, 220}};
    img.point3d_ids = {-1, -1};
    rec.images[k] = img;
  }
  rec.addPoint({0.1, 0.2, 3}, {{1, 0}, {2, 1}});
  TempDir dir("model");
  writeColmapText(rec, dir.path());
  const Reconstruction back = readColmapText(dir.path());
  ASSERT_EQ(back.images.size(), 2u);
  ASSERT_EQ(back.points.size(), 1u);
  EXPECT_NEAR(back.cameras.at(1).cx(), 319.5, 1e-9);
  EXPECT_NEAR(back.cameras.at(1).params[3], -0.05, 1e-12);
  EXPECT_NEAR(back.images.at(2).points2d[1].x(), 200, 1e-6);
  EXPECT_EQ(back.images.at(2).point3d_ids[1], back.points.begin()->first);
  // The images.txt keypoints carry COLMAP's +0.5 shift.
  std::ifstream in(dir / "images.txt");
  std::string all((std::istreambuf_iterator<char>(in)), {});
  EXPECT_NE(all.find("100.5 120.5"), std::string::npos);

  writePointsPly(rec, dir / "p.ply");
  writeBundler(rec, dir / "bundle.out", dir / "list.txt");
  writeNvm(rec, dir / "m.nvm");
  EXPECT_GT(fs::file_size(dir / "p.ply"), 15u);
  std::ifstream b(dir / "bundle.out");
  std::string header;
  std::getline(b, header);
  int ncam = 0, npts = 0;
  b >> ncam >> npts;
  EXPECT_EQ(ncam, 2);
  EXPECT_EQ(npts, 1);
}

TEST(ModelIO, MalformedFileNamesFile) {
  TempDir dir("badmodel");
  std::ofstream(dir / "cameras.txt") << "1 RADIAL 640\n";
  std::ofstream(dir / "images.txt") << "";
  try {
    readColmapText(dir.path());
    FAIL();
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("cameras.txt"), std::string::npos);
  }
}
