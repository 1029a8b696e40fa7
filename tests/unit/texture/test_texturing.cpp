#include <gtest/gtest.h>

#include <cmath>

#include "base/progress.h"
#include "mesh/triangle_mesh.h"
#include "mvs/dense_view.h"
#include "texture/texturing.h"

using namespace parallax;

namespace {

// A 100 x 100 pinhole camera at the origin looking down +z, and a photo whose blue and green
// channels grow with x and y (red constant): any pixel's colour says where it came from.
DenseView camera() {
  DenseView v;
  v.image_id = 1, v.name = "photo.png", v.width = 100, v.height = 100;
  v.K << 100, 0, 50, 0, 100, 50, 0, 0, 1;
  return v;
}
cv::Mat gradientPhoto() {
  cv::Mat img(100, 100, CV_8UC3);
  for (int y = 0; y < 100; ++y)
    for (int x = 0; x < 100; ++x) img.at<cv::Vec3b>(y, x) = cv::Vec3b(uint8_t(2 * x + 20), uint8_t(2 * y + 20), 128);
  return img;
}

// A 4 x 4 grid of squares in the plane z = 5 facing the camera, and one triangle behind it.
TriangleMesh planeAndAHiddenTriangle() {
  TriangleMesh m;
  for (int y = 0; y <= 4; ++y)
    for (int x = 0; x <= 4; ++x) m.vertices.emplace_back(float(x) - 2.f, float(y) - 2.f, 5.f);
  for (int y = 0; y < 4; ++y)
    for (int x = 0; x < 4; ++x) {
      const int a = y * 5 + x, b = a + 1, c = a + 6, d = a + 5;
      m.faces.emplace_back(a, c, b);  // wound to face -z, towards the camera
      m.faces.emplace_back(a, d, c);
    }
  const int n = int(m.vertices.size());
  m.vertices.emplace_back(0.f, 0.f, -5.f);
  m.vertices.emplace_back(1.f, 0.f, -5.f);
  m.vertices.emplace_back(0.f, 1.f, -5.f);
  m.faces.emplace_back(n, n + 1, n + 2);
  return m;
}

}  // namespace

// The plane is one chart from the one photo; the hidden triangle a cell of its own. Every uv lies on
// the page, and the page at each face's centre has the photo's colour where that centre projects.
TEST(Texturing, PageHoldsThePhotosColoursWhereTheFacesProject) {
  TriangleMesh m = planeAndAHiddenTriangle();
  const DenseView view = camera();
  const cv::Mat photo = gradientPhoto();
  TextureOptions o;
  o.page_size = 256;
  TextureReport report;
  const std::vector<cv::Mat> pages = textureMesh(m, {TextureInput{view, photo}}, o, Progress(), report);
  ASSERT_EQ(pages.size(), 1u);
  EXPECT_EQ(report.faces, 33u);
  EXPECT_EQ(report.unseen_faces, 1u);
  EXPECT_EQ(report.charts, 1u);
  EXPECT_EQ(report.seam_edges_share, 0.0);
  ASSERT_EQ(m.uvs.size(), 3 * m.faces.size());
  for (const auto& uv : m.uvs) {
    EXPECT_GE(uv.x(), 0.f);
    EXPECT_LE(uv.x(), 1.f);
    EXPECT_GE(uv.y(), 0.f);
    EXPECT_LE(uv.y(), 1.f);
  }
  const cv::Mat& page = pages[0];
  double worst = 0;
  for (int f = 0; f < 32; ++f) {
    const Eigen::Vector2f uv = (m.uvs[3 * f] + m.uvs[3 * f + 1] + m.uvs[3 * f + 2]) / 3.f;
    const int px = int(std::lround(uv.x() * page.cols - 0.5f)), py = int(std::lround((1.f - uv.y()) * page.rows - 0.5f));
    const Eigen::Vector3d centre = ((m.vertices[m.faces[f][0]] + m.vertices[m.faces[f][1]] + m.vertices[m.faces[f][2]]) / 3.f).cast<double>();
    Eigen::Vector2d p;
    double z;
    ASSERT_TRUE(view.project(centre, &p, &z));
    const cv::Vec3b want = photo.at<cv::Vec3b>(int(std::lround(p.y())), int(std::lround(p.x())));
    const cv::Vec3b got = page.at<cv::Vec3b>(py, px);
    for (int c = 0; c < 3; ++c) worst = std::max(worst, std::abs(double(got[c]) - double(want[c])));
  }
  EXPECT_LE(worst, 4.0);  // within a pixel of the photo's gradient (2 levels a pixel)
}
