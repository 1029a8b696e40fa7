// GUI tests (QtTest) under Xvfb: the new-project flow to a sparse model, the viewport's picture,
// cancelling, the generated parameter panel, and the offscreen renderer against the viewport.
#include <fstream>
#include <iostream>

#include <QAction>
#include <QApplication>
#include <QElapsedTimer>
#include <QImage>
#include <QSignalSpy>
#include <QComboBox>
#include <QDialogButtonBox>
#include <QDir>
#include <QLineEdit>
#include <QLabel>
#include <QFormLayout>
#include <QToolButton>
#include <QSpinBox>
#include <QSurfaceFormat>
#include <QMouseEvent>
#include <QPushButton>
#include <QTest>
#include <QUndoStack>
#include <QVTKOpenGLNativeWidget.h>

#include "base/atomic_file.h"
#include "eval/synthetic_scene.h"
#include "io/image_codec.h"
#include "io/model_io.h"
#include "support/test_support.h"
#include "io/ply_cloud.h"
#include "io/ply_mesh.h"
#include "mesh/mesh_cleanup.h"
#include "pipeline/hole_edits.h"
#include "pipeline/stereo_project.h"
#include "widgets/export_dialog.h"
#include "widgets/holes_panel.h"
#include "widgets/image_browser.h"
#include "widgets/new_project_dialog.h"
#include "widgets/main_window.h"
#include "widgets/parameter_panel.h"
#include "widgets/project_tree.h"
#include "widgets/region_panel.h"
#include "widgets/viewport.h"
#include "widgets/box_handles.h"

using namespace parallax;
using namespace parallax::test;
using parallax::ui::MainWindow;

namespace {

struct PixelStats {
  double coverage = 0;          // share of pixels that differ from the background
  double r = 0, g = 0, b = 0;   // mean colour of those pixels
};

PixelStats stats(const QImage& in, const QColor& background) {
  const QImage img = in.convertToFormat(QImage::Format_RGB888);
  PixelStats s;
  long n = 0;
  for (int y = 0; y < img.height(); ++y)
    for (int x = 0; x < img.width(); ++x) {
      const QColor c = img.pixelColor(x, y);
      if (std::abs(c.red() - background.red()) + std::abs(c.green() - background.green()) +
              std::abs(c.blue() - background.blue()) < 24)
        continue;
      ++n;
      s.r += c.red();
      s.g += c.green();
      s.b += c.blue();
    }
  if (n) { s.r /= n; s.g /= n; s.b /= n; }
  s.coverage = static_cast<double>(n) / (img.width() * img.height());
  return s;
}

const QColor kBackground(26, 28, 33);  // SceneStyle's default background (0.10, 0.11, 0.13)

void saveShot(const QImage& img, const char* name) {
  if (const char* dir = std::getenv("PARALLAX_SCREENSHOT_DIR")) img.save(QString(dir) + "/" + name);
}

// An axis-aligned box over the middle of a project's sparse cloud: along each axis from the
// points' `q` quantile to their 1 - q quantile.
OrientedBox sparseMiddleBox(const fs::path& project, double q) {
  std::vector<double> xyz[3];
  for (const auto& [id, pt] : readColmapText(project / "sparse").points)
    for (int k = 0; k < 3; ++k) xyz[k].push_back(pt.xyz[k]);
  OrientedBox box;
  for (int k = 0; k < 3; ++k) {
    std::sort(xyz[k].begin(), xyz[k].end());
    const size_t n = xyz[k].size();
    const double lo = xyz[k][static_cast<size_t>(q * n)], hi = xyz[k][static_cast<size_t>((1 - q) * n)];
    box.centre[k] = 0.5 * (lo + hi);
    box.size[k] = hi - lo;
  }
  return box;
}

}  // namespace

class GuiTest : public QObject {
  Q_OBJECT
 private:
  std::unique_ptr<TempDir> dir_;
  fs::path images_, project_;

 private slots:
  void initTestCase() {
    dir_ = std::make_unique<TempDir>("gui");
    SampleOptions opt;
    opt.views = 12;
    writeSyntheticSample(dir_->path() / "scene", opt, Progress());
    images_ = dir_->path() / "scene" / "images";
    project_ = dir_->path() / "project";
  }

  // The functions after the first work on the project it makes (the photos-to-model run is minutes):
  // run alone, they say so instead of waiting on a dialog about a missing project.
  void init() {
    static const QStringList needs_project = {"holeRepairByClickWithUndoRedoAndReopen", "exportFromGuiOpensInMeshLabAndBlender",
                                              "offscreenRenderMatchesViewportForDenseCloudAndTexturedModel",
                                              "cancelLeavesProjectUnchanged", "parameterPanelWritesProjectAndCliSeesIt",
                                              "executorSettingsAreSavedInTheProject"};
    if (needs_project.contains(QTest::currentTestFunction()) && !fs::exists(project_ / "mesh" / "mesh.ply"))
      QSKIP("needs the project newProjectFlowRunsToSparseModel makes: run it first (gui_test newProjectFlowRunsToSparseModel "
            "<this function>) or the whole gui_test");
  }

  void newProjectFlowRunsToSparseModel() {
    MainWindow w;
    w.resize(1200, 800);
    w.show();
    QVERIFY(QTest::qWaitForWindowExposed(&w));
    {
      // The dialog a first-time user starts from, as the README shows it.
      ui::NewProjectDialog dlg(&w);
      dlg.setImagesDir(QString::fromStdString(images_.string()));
      dlg.show();
      QTest::qWait(50);
      QVERIFY(dlg.projectDir().size() > 0);
      saveShot(dlg.grab().toImage(), "new_project.png");
    }
    {
      // Typed instead of browsed: the same count and proposal; an emptied project folder is refused
      // in words, and the dialog stays open.
      ui::NewProjectDialog dlg(&w);
      dlg.show();
      auto* images = dlg.findChild<QLineEdit*>("imagesDir");
      auto* project = dlg.findChild<QLineEdit*>("projectDir");
      QVERIFY(images && project);
      QTest::keyClicks(images, QString::fromStdString(images_.string()));
      QVERIFY2(dlg.message().contains("photos found"), qPrintable(dlg.message()));
      QCOMPARE(dlg.projectDir(), QDir::cleanPath(QString::fromStdString(images_.string())) + "-parallax");
      project->clear();
      QVERIFY(dlg.problemWithChoice().contains("project folder"));
      auto* box = dlg.findChild<QDialogButtonBox*>();
      QAbstractButton* create = nullptr;
      for (QAbstractButton* b : box->buttons())
        if (box->buttonRole(b) == QDialogButtonBox::AcceptRole) create = b;
      QVERIFY(create);
      QTest::mouseClick(create, Qt::LeftButton);
      QVERIFY(dlg.isVisible());
      QVERIFY2(dlg.message().contains("Choose a project folder"), qPrintable(dlg.message()));
    }
    QVERIFY(w.createProject(QString::fromStdString(images_.string()), QString::fromStdString(project_.string()), "fast"));
    QSignalSpy spy(&w, &MainWindow::runFinished);
    QSignalSpy overall(&w, &MainWindow::overallProgress);
    w.runAll();
    QVERIFY(spy.wait(600000));
    QCOMPARE(spy.first().at(0).toBool(), true);
    // One progress over the whole run, never going back, with an estimate of the time left.
    QVERIFY(overall.count() > 20);
    double last = 0;
    int estimates = 0;
    for (const auto& e : overall) {
      QVERIFY(e.at(0).toDouble() >= last);
      last = e.at(0).toDouble();
      estimates += e.at(1).toDouble() > 0;
    }
    QVERIFY2(last > 0.99, qPrintable(QString::number(last)));
    QVERIFY(estimates > 5);
    // The tree mirrors the project's counts.
    QCOMPARE(w.tree()->item("images")->text(1), QString("12 usable / 12"));
    QVERIFY2(w.tree()->item("sfm")->text(1).startsWith("12 / 12 registered"), qPrintable(w.tree()->item("sfm")->text(1)));
    QCOMPARE(w.tree()->item("cameras")->text(1), QString("1 camera(s)"));
    // Run goes on to the textured model, and the tree says what each surface stage made.
    QVERIFY2(w.tree()->item("dense")->text(1).contains(" points from 12 / 12 views"), qPrintable(w.tree()->item("dense")->text(1)));
    const auto& ms = w.project()->stages.at("mesh").summary;
    QCOMPARE(w.tree()->item("mesh")->text(1), QString("%1 vertices, %2 faces, %3 pieces").arg(ms.value("vertices", 0))
                                                  .arg(ms.value("faces", 0)).arg(ms.value("components", 0)));
    const auto& hs = w.project()->stages.at("holes").summary;
    QCOMPARE(w.tree()->item("holes")->text(1), QString("%1 filled, %2 open").arg(hs.value("filled", 0)).arg(hs.value("open_after", 0)));
    QVERIFY2(w.tree()->item("texture")->text(1).contains(" px"), qPrintable(w.tree()->item("texture")->text(1)));
    QVERIFY2(w.tree()->item("export")->text(1).contains("files in export/"), qPrintable(w.tree()->item("export")->text(1)));
    QVERIFY(fs::exists(project_ / "export" / "model.glb"));
    // The viewport shows the textured model (its colours come from the same photos as the cloud's).
    QTest::qWait(200);
    const QImage shot = w.viewport()->screenshot();
    saveShot(w.grab().toImage(), "main_window.png");
    saveShot(shot, "viewport.png");
    const PixelStats s = stats(shot, kBackground);
    QVERIFY2(s.coverage > 0.02, qPrintable(QString("coverage %1").arg(s.coverage)));
    const Reconstruction rec = readColmapText(project_ / "sparse");
    double r = 0, g = 0, b = 0;
    for (const auto& [id, p] : rec.points) { r += p.color[0]; g += p.color[1]; b += p.color[2]; }
    r /= rec.points.size(); g /= rec.points.size(); b /= rec.points.size();
    // Camera frustums (yellow) and blending shift the mean a little; the cloud's colours dominate.
    QVERIFY2(std::abs(s.r - r) < 60 && std::abs(s.g - g) < 60 && std::abs(s.b - b) < 60,
             qPrintable(QString("screen %1 %2 %3 vs cloud %4 %5 %6").arg(s.r).arg(s.g).arg(s.b).arg(r).arg(g).arg(b)));
    // Each surface item shows what it holds, in the colours of its data.
    auto meanColour = [](const std::vector<std::array<uint8_t, 3>>& c) {
      std::array<double, 3> m{0, 0, 0};
      for (const auto& x : c)
        for (int k = 0; k < 3; ++k) m[k] += x[k];
      for (int k = 0; k < 3; ++k) m[k] /= std::max<size_t>(1, c.size());
      return m;
    };
    const PointCloud dense = readCloudPly(project_ / "dense" / "fused.ply");
    const TriangleMesh raw = readMeshPly(project_ / "mesh" / "mesh.ply");
    const std::pair<const char*, std::array<double, 3>> views[] = {
        {"dense", meanColour(dense.rgb)}, {"mesh", meanColour(raw.colors)}, {"texture", meanColour(raw.colors)}};
    for (const auto& [item, expect] : views) {
      w.tree()->setCurrentItem(w.tree()->item(item));
      QCOMPARE(w.shownItem(), QString(item));
      w.viewport()->setView("iso");
      QTest::qWait(100);
      const QImage view = w.viewport()->screenshot();
      saveShot(view, (std::string("view_") + item + ".png").c_str());
      const PixelStats v = stats(view, kBackground);
      QVERIFY2(v.coverage > 0.03, qPrintable(QString("%1: coverage %2").arg(item).arg(v.coverage)));
      // Lighting darkens the shaded views somewhat; the data's colours still dominate.
      QVERIFY2(std::abs(v.r - expect[0]) < 70 && std::abs(v.g - expect[1]) < 70 && std::abs(v.b - expect[2]) < 70,
               qPrintable(QString("%1: screen %2 %3 %4 vs data %5 %6 %7").arg(item).arg(v.r).arg(v.g).arg(v.b)
                              .arg(expect[0]).arg(expect[1]).arg(expect[2])));
    }
    QCOMPARE(w.viewport()->meshMode(), QString("auto"));
    QVERIFY(w.viewport()->mesh()->mesh.hasTexture());
    // The dense cloud coloured by its normals: the same points, other colours.
    w.tree()->setCurrentItem(w.tree()->item("dense"));
    w.viewport()->setView("iso");
    const PixelStats photo = stats(w.viewport()->screenshot(), kBackground);
    w.viewport()->setColourByNormal(true);
    const QImage by_normal = w.viewport()->screenshot();
    saveShot(by_normal, "view_dense_normals.png");
    const PixelStats normal = stats(by_normal, kBackground);
    w.viewport()->setColourByNormal(false);
    // The sparse cloud on top of the dense one, on request.
    QVERIFY(w.viewport()->scene().sparseOverlayActor() && !w.viewport()->scene().sparseOverlayActor()->GetVisibility());
    w.viewport()->setSparseShown(true);
    QVERIFY(w.viewport()->scene().sparseOverlayActor()->GetVisibility());
    long magenta = 0;
    const QImage with_sparse = w.viewport()->screenshot().convertToFormat(QImage::Format_RGB888);
    for (int y = 0; y < with_sparse.height(); ++y)
      for (int x = 0; x < with_sparse.width(); ++x) {
        const QColor c = with_sparse.pixelColor(x, y);
        magenta += c.red() > 230 && c.green() < 90 && c.blue() > 180;
      }
    QVERIFY2(magenta > 200, qPrintable(QString("%1 sparse-point pixels").arg(magenta)));
    w.viewport()->setSparseShown(false);
    QVERIFY2(std::abs(normal.coverage - photo.coverage) < 0.2 * photo.coverage,
             qPrintable(QString("coverage %1 vs %2").arg(normal.coverage).arg(photo.coverage)));
    QVERIFY2(std::abs(normal.r - photo.r) + std::abs(normal.g - photo.g) + std::abs(normal.b - photo.b) > 30,
             qPrintable(QString("normals %1 %2 %3 vs photo %4 %5 %6").arg(normal.r).arg(normal.g).arg(normal.b)
                            .arg(photo.r).arg(photo.g).arg(photo.b)));
    // The image browser draws keypoints and verified matches.
    w.showImagesTab();
    QTest::qWait(100);
    w.images()->showImage(1);
    QVERIFY(w.images()->keypointsShown() > 500);
    w.images()->showImage(1, 2);
    QVERIFY(w.images()->matchesShown() > 50);
    QTest::qWait(100);
    saveShot(w.grab().toImage(), "image_browser.png");
    // The dense stage's depth and normal maps of the photo, in colour, black where nothing was measured.
    for (const char* mode : {"depth", "normal"}) {
      w.images()->setMapMode(mode);
      w.images()->showImage(1);
      QTest::qWait(50);
      QVERIFY2(w.images()->mapCoverage() > 0.2, qPrintable(w.images()->caption()));
      const QImage map = w.images()->currentPicture();
      QVERIFY(!map.isNull());
      const PixelStats ms = stats(map, QColor(0, 0, 0));
      QVERIFY2(ms.coverage > 0.2, qPrintable(QString("%1 map: %2 coloured").arg(mode).arg(ms.coverage)));
      // Normals of surfaces seen from the front are mostly blue.
      if (std::string(mode) == "normal") QVERIFY2(ms.b > ms.r, qPrintable(QString("normal map mean %1 %2 %3").arg(ms.r).arg(ms.g).arg(ms.b)));
      saveShot(w.grab().toImage(), (std::string("image_browser_") + mode + ".png").c_str());
    }
    // Why the rest has no depth: the verdicts in colour, the shares in words.
    w.images()->setMapMode("why");
    w.images()->showImage(1);
    QTest::qWait(50);
    QVERIFY2(w.images()->caption().contains("too dark") && w.images()->mapCoverage() > 0.2, qPrintable(w.images()->caption()));
    const PixelStats why = stats(w.images()->currentPicture(), QColor(0, 0, 0));
    QVERIFY2(why.g > why.r && why.coverage > 0.5, qPrintable(QString("verdicts mean %1 %2 %3").arg(why.r).arg(why.g).arg(why.b)));
    saveShot(w.grab().toImage(), "image_browser_why.png");
    w.images()->setMapMode("photo");
    w.show3DTab();
  }

  void holeRepairByClickWithUndoRedoAndReopen() {
    // Two round holes cut on purpose into the sample's mesh, beside whatever holes it has already.
    // Sizes from the mesh: the project's frame is the reconstruction's own, not the truth's.
    TriangleMesh cut = readMeshPly(project_ / "mesh" / "mesh.ply");
    Eigen::Vector3f lo = cut.vertices[0], hi = cut.vertices[0];
    for (const auto& v : cut.vertices) lo = lo.cwiseMin(v), hi = hi.cwiseMax(v);
    const float size = (hi - lo).norm(), radius = 0.015f * size;
    const std::vector<Eigen::Vector3f> centres = cutRoundHoles(cut, 2, radius, 0.2f * size, 3 * radius);
    QCOMPARE(centres.size(), size_t(2));
    writeMeshPly(cut, project_ / "mesh" / "mesh.ply");
    MainWindow w;
    w.resize(1400, 900);
    w.show();
    QVERIFY(QTest::qWaitForWindowExposed(&w));
    QVERIFY(w.openProject(QString::fromStdString(project_.string())));
    // The status bar speaks of the project on show, not of none.
    QVERIFY2(w.statusText().startsWith("Project ") && !w.statusText().contains("No project"), qPrintable(w.statusText()));
    w.parameters()->showStage(w.project(), "holes");
    QCOMPARE(w.parameters()->setValueText("auto_fill", "false"), QString());
    QSignalSpy spy(&w, &MainWindow::runFinished);
    w.runStages({"holes"}, /*force=*/true);
    QVERIFY(spy.wait(120000));
    QVERIFY2(spy.takeFirst().at(0).toBool(), qPrintable(w.lastMessage()));
    // The Holes item shows the mesh with its rims; the panel lists every hole.
    w.tree()->setCurrentItem(w.tree()->item("holes"));
    QCOMPARE(w.shownItem(), QString("holes"));
    QCOMPARE(w.viewport()->meshMode(), QString("holes"));
    const HoleList list = w.holesPanel()->holes();
    QVERIFY(list.holes.size() >= 2);
    QCOMPARE(w.holesPanel()->rows(), int(list.holes.size()));
    QCOMPARE(list.open, list.holes.size());
    int target = -1;
    for (const auto& h : list.holes)
      if ((h.centre.cast<float>() - centres[0]).norm() < radius) target = h.id;
    QVERIFY(target >= 0);
    const auto before = w.project()->stages.at("holes").summary;
    // Fly to the hole, then click a few pixels off its rim in the viewport: that selects it.
    w.viewport()->flyToHole(target);
    w.viewport()->highlightHole(-1);
    QTest::qWait(100);
    const HoleInfo* h = list.find(target);
    QPoint at;
    QVERIFY(w.viewport()->widgetPointOf(h->rim[h->rim.size() / 3].cast<double>(), at));
    at += QPoint(3, 2);
    QVERIFY(w.viewport()->vtkWidget()->rect().contains(at));
    QSignalSpy clicked(w.viewport(), &ui::Viewport::holeClicked);
    QTest::mouseClick(w.viewport()->vtkWidget(), Qt::LeftButton, Qt::NoModifier, at);
    QCOMPARE(clicked.count(), 1);
    QCOMPARE(clicked.first().at(0).toInt(), target);
    QCOMPARE(w.holesPanel()->selectedHole(), target);
    // The selected rim is drawn in bright yellow.
    const QImage shot = w.viewport()->screenshot();
    saveShot(w.grab().toImage(), "hole_selected.png");
    long yellow = 0;
    const QImage rgb = shot.convertToFormat(QImage::Format_RGB888);
    for (int y = 0; y < rgb.height(); ++y)
      for (int x = 0; x < rgb.width(); ++x) {
        const QColor c = rgb.pixelColor(x, y);
        yellow += c.red() > 200 && c.green() > 170 && c.blue() < 80;
      }
    QVERIFY2(yellow > 100, qPrintable(QString("%1 yellow pixels").arg(yellow)));
    // Fill selected: one hole fewer, the mesh stays manifold.
    QTest::mouseClick(w.holesPanel()->fillSelectedButton(), Qt::LeftButton);
    QVERIFY(spy.wait(120000));
    QVERIFY2(spy.takeFirst().at(0).toBool(), qPrintable(w.lastMessage()));
    auto summary = [&] { return w.project()->stages.at("holes").summary; };
    QCOMPARE(summary()["filled"].get<size_t>(), size_t(1));
    QCOMPARE(summary()["open_after"].get<size_t>(), before["open_after"].get<size_t>() - 1);
    const MeshTopology t = analyseTopology(readMeshPly(project_ / "mesh" / "mesh_filled.ply"));
    QCOMPARE(t.non_manifold_edges + t.non_manifold_vertices, size_t(0));
    QCOMPARE(t.boundary_loops, before["open_after"].get<size_t>() - 1);
    QCOMPARE(w.holesPanel()->holes().find(target)->status, std::string("filled by hand"));
    QCOMPARE(w.undoStack()->count(), 1);
    // Undo (Ctrl+Z): the same vertex and face counts as before the fill; redo (Ctrl+Shift+Z) fills again.
    w.activateWindow();
    QVERIFY(QTest::qWaitForWindowActive(&w));
    QTest::keyClick(&w, Qt::Key_Z, Qt::ControlModifier);
    QVERIFY(spy.wait(120000));
    QVERIFY(spy.takeFirst().at(0).toBool());
    QCOMPARE(summary()["filled"].get<size_t>(), size_t(0));
    QCOMPARE(summary()["vertices"].get<size_t>(), before["vertices"].get<size_t>());
    QCOMPARE(summary()["faces"].get<size_t>(), before["faces"].get<size_t>());
    QVERIFY(readHoleEdits(*w.project()).empty());
    QTest::keyClick(&w, Qt::Key_Z, Qt::ControlModifier | Qt::ShiftModifier);
    QVERIFY(spy.wait(120000));
    QVERIFY(spy.takeFirst().at(0).toBool());
    QCOMPARE(summary()["filled"].get<size_t>(), size_t(1));
    const size_t filled_faces = summary()["faces"].get<size_t>();
    // Reopened, the project shows the repaired mesh and its undo history.
    MainWindow again;
    again.show();
    QVERIFY(again.openProject(QString::fromStdString(project_.string())));
    again.tree()->setCurrentItem(again.tree()->item("holes"));
    QCOMPARE(again.undoStack()->count(), 1);
    QCOMPARE(again.holesPanel()->holes().find(target)->status, std::string("filled by hand"));
    QVERIFY(again.viewport()->mesh() && again.viewport()->mesh()->file.filename() == "mesh_filled.ply");
    QCOMPARE(again.viewport()->mesh()->mesh.faces.size(), filled_faces);
    QVERIFY2(again.tree()->item("holes")->text(1).startsWith("1 filled"), qPrintable(again.tree()->item("holes")->text(1)));
  }

  void exportFromGuiOpensInMeshLabAndBlender() {
    MainWindow w;
    w.show();
    QVERIFY(w.openProject(QString::fromStdString(project_.string())));
    // The dialog's preview says what will be written and where.
    ui::ExportDialog dlg(Pipeline(), *w.project(), &w);
    QVERIFY2(dlg.preview().contains("triangles") && dlg.preview().contains(QString::fromStdString(project_.string())),
             qPrintable(dlg.preview()));
    dlg.setChoice("obj", true);
    dlg.setChoice("glb", true);
    dlg.setChoice("ply", true);
    dlg.show();
    QTest::qWait(50);
    saveShot(dlg.grab().toImage(), "export_dialog.png");
    dlg.hide();
    QSignalSpy spy(&w, &MainWindow::runFinished);
    w.exportModel(dlg.choices());
    QVERIFY(spy.wait(600000));
    QVERIFY2(spy.first().at(0).toBool(), qPrintable(w.lastMessage()));
    const fs::path dir = project_ / "export";
    QVERIFY2(w.lastExportMessage().contains(QString::fromStdString(dir.string())) && w.lastExportMessage().contains("model.glb"),
             qPrintable(w.lastExportMessage()));
    // The exported model is the repaired one (the fill by hand of the hole test is in it).
    const TriangleMesh model = readMeshPly(project_ / "texture" / "model.ply");
    QCOMPARE(model.faces.size(), readMeshPly(project_ / "mesh" / "mesh_filled.ply").faces.size());
    if (haveClient("blender")) {
      QVERIFY(w.openCommand("blender").join(" ").contains("model.glb"));
      for (const char* name : {"model.obj", "model.glb"}) {
        const nlohmann::json b = blenderCounts(dir / name);
        QVERIFY2(!b.contains("error"), qPrintable(QString::fromStdString(b.dump())));
        QCOMPARE(b["faces"].get<size_t>(), model.faces.size());
        QVERIFY2(!b["images"].empty(), name);
      }
    } else if (inCI()) {
      QFAIL("blender missing in CI (packaging/install-deps.sh installs it)");
    }
    if (haveClient("meshlabserver") && haveClient("xvfb-run")) {
      QVERIFY(w.openCommand("meshlab").join(" ").contains("model.ply"));
      size_t v = 0, f = 0;
      std::string log;
      QVERIFY2(meshlabCounts(dir / "model.ply", dir_->path(), &v, &f, &log), log.c_str());
      QCOMPARE(f, model.faces.size());
      QCOMPARE(v, model.vertices.size());
    } else if (inCI()) {
      QFAIL("meshlabserver missing in CI (packaging/install-deps.sh installs meshlab)");
    }
  }

  void offscreenRenderMatchesViewportForDenseCloudAndTexturedModel() {
    MainWindow w;
    w.show();
    QVERIFY(w.openProject(QString::fromStdString(project_.string())));
    w.viewport()->vtkWidget()->setFixedSize(640, 480);
    QTest::qWait(200);
    const std::pair<const char*, const char*> cases[] = {{"dense", "points"}, {"texture", "textured"}};
    for (const auto& [item, mode] : cases) {
      w.tree()->setCurrentItem(w.tree()->item(item));
      w.viewport()->setView("iso");
      QTest::qWait(100);
      const QImage gui = w.viewport()->screenshot();
      QCOMPARE(gui.width(), 640);
      const fs::path png = dir_->path() / (std::string("offscreen_") + item + ".png");
      std::string out;
      QCOMPARE(runCommand("env -u DISPLAY " + cliPath() + " render " + project_.string() + " --out " + png.string() +
                              " --view iso --size 640x480 --mode " + mode, &out), 0);
      const QImage off(QString::fromStdString(png.string()));
      QVERIFY(!off.isNull());
      saveShot(gui, (std::string("gui_") + item + ".png").c_str());
      saveShot(off, (std::string("offscreen_") + item + ".png").c_str());
      const PixelStats a = stats(gui, kBackground), b = stats(off, kBackground);
      std::cout << "[ MEASURED ] " << item << ": coverage gui " << a.coverage << " offscreen " << b.coverage << ", mean colour gui "
                << a.r << " " << a.g << " " << a.b << " offscreen " << b.r << " " << b.g << " " << b.b << "\n";
      QVERIFY2(b.coverage > 0.03, qPrintable(QString("%1: offscreen coverage %2").arg(item).arg(b.coverage)));
      QVERIFY2(std::abs(a.coverage - b.coverage) < 0.2 * std::max(a.coverage, b.coverage),
               qPrintable(QString("%1: coverage gui %2 offscreen %3").arg(item).arg(a.coverage).arg(b.coverage)));
      QVERIFY2(std::abs(a.r - b.r) < 20 && std::abs(a.g - b.g) < 20 && std::abs(a.b - b.b) < 20,
               qPrintable(QString("%1: mean colour gui %2 %3 %4 offscreen %5 %6 %7").arg(item).arg(a.r).arg(a.g).arg(a.b)
                              .arg(b.r).arg(b.g).arg(b.b)));
    }
    // Turning a big model with the mouse draws its subsample; releasing draws it whole again.
    QVERIFY(w.viewport()->scene().hasInteractiveStandIn());
    QWidget* vtk = w.viewport()->vtkWidget();
    const QPoint c = vtk->rect().center();
    auto send = [&](QEvent::Type type, const QPoint& at, Qt::MouseButtons buttons) {
      QMouseEvent e(type, at, vtk->mapToGlobal(at), Qt::LeftButton, buttons, Qt::NoModifier);
      QApplication::sendEvent(vtk, &e);
    };
    send(QEvent::MouseButtonPress, c, Qt::LeftButton);
    for (int i = 1; i <= 5; ++i) send(QEvent::MouseMove, c + QPoint(8 * i, 2 * i), Qt::LeftButton);
    QVERIFY(w.viewport()->scene().interacting());
    send(QEvent::MouseButtonRelease, c + QPoint(40, 10), Qt::NoButton);
    QVERIFY(!w.viewport()->scene().interacting());
    const double still = w.viewport()->measureFps(6), turning = w.viewport()->measureFps(6, true);
    std::cout << "[ MEASURED ] sample textured model (" << w.viewport()->mesh()->mesh.faces.size() << " faces): " << still
              << " fps still, " << turning << " fps while turning (Xvfb, software rendering)\n";
    QVERIFY(turning > 0 && still > 0);
  }

  void cancelLeavesProjectUnchanged() {
    MainWindow w;
    w.show();
    QVERIFY(w.openProject(QString::fromStdString(project_.string())));
    const std::string json_before = readTextFile(project_ / "project.json");
    const std::string images_before = readTextFile(project_ / "sparse" / "images.txt");
    QSignalSpy spy(&w, &MainWindow::runFinished);
    w.runStages({"features", "match", "sfm"}, /*force=*/true);
    // Well inside the features stage (about 1 s for these 12 photos): at 400 ms it could already
    // have finished on a quiet machine, and the cancel then met a later stage.
    QTest::qWait(100);
    QVERIFY(w.busy());
    QElapsedTimer t;
    t.start();
    w.cancel();
    QVERIFY(spy.wait(5000));
    QVERIFY2(t.elapsed() < 1000, qPrintable(QString("idle after %1 ms").arg(t.elapsed())));
    QCOMPARE(spy.first().at(1).toBool(), true);  // cancelled
    QVERIFY(!w.busy());
    QCOMPARE(readTextFile(project_ / "project.json"), json_before);
    QCOMPARE(readTextFile(project_ / "sparse" / "images.txt"), images_before);
    QVERIFY(w.tree()->item("sfm")->text(1).startsWith("12 / 12 registered"));
  }

  void parameterPanelWritesProjectAndCliSeesIt() {
    MainWindow w;
    w.show();
    QVERIFY(w.openProject(QString::fromStdString(project_.string())));
    w.parameters()->showStage(w.project(), "features");
    auto* box = qobject_cast<QSpinBox*>(w.parameters()->editorFor("max_features"));
    QVERIFY(box);
    QVERIFY(!box->toolTip().isEmpty());
    // Labels in words; the expert knobs folded under "More" until asked for.
    QCOMPARE(w.parameters()->labelFor("max_features"), QString("Most features per photo"));
    QVERIFY(!w.parameters()->isFolded("max_features"));
    QVERIFY(w.parameters()->isFolded("contrast_threshold"));
    QVERIFY(!w.parameters()->editorFor("contrast_threshold")->isVisible());
    w.parameters()->setMoreShown(true);
    QVERIFY(w.parameters()->editorFor("contrast_threshold")->isVisible());
    // An invalid value is refused with the reason, and nothing is written.
    const std::string before = readTextFile(project_ / "project.json");
    const QString why = w.parameters()->setValueText("max_features", "5");
    QVERIFY2(why.contains("between"), qPrintable(why));
    QCOMPARE(readTextFile(project_ / "project.json"), before);
    // A valid one lands in project.json ...
    QCOMPARE(w.parameters()->setValueText("max_features", "3000"), QString());
    const auto j = nlohmann::json::parse(readTextFile(project_ / "project.json"));
    QCOMPARE(j["stages"]["features"]["params"]["max_features"].get<int>(), 3000);
    // ... and the CLI runs with it, once the window has let go of the project (one writer at a time).
    std::string out;
    QCOMPARE(runCommand(cliPath() + " features " + project_.string(), &out), 1);
    QVERIFY2(out.find("project is in use by process " + std::to_string(QCoreApplication::applicationPid())) != std::string::npos, out.c_str());
    QVERIFY(w.closeProject());
    QCOMPARE(runCommand(cliPath() + " features " + project_.string(), &out), 0);
    const auto j2 = nlohmann::json::parse(readTextFile(project_ / "project.json"));
    QCOMPARE(j2["stages"]["features"]["used_params"]["max_features"].get<int>(), 3000);
    // A choice is listed in words; picking one writes its value ("per-folder") to project.json.
    QVERIFY(w.openProject(QString::fromStdString(project_.string())));
    w.parameters()->showStage(w.project(), "import");
    auto* modes = qobject_cast<QComboBox*>(w.parameters()->editorFor("camera_mode"));
    QVERIFY(modes);
    QCOMPARE(modes->currentText(), QString("One per camera model"));
    const int folder = modes->findData(QString("per-folder"));
    QVERIFY(folder >= 0);
    QCOMPARE(modes->itemText(folder), QString("One per subfolder"));
    QCoreApplication::processEvents();  // lay the new rows out before the picture
    saveShot(w.parameters()->grab().toImage(), "import_panel.png");
    modes->setCurrentIndex(folder);
    const auto j3 = nlohmann::json::parse(readTextFile(project_ / "project.json"));
    QCOMPARE(j3["stages"]["import"]["params"]["camera_mode"].get<std::string>(), std::string("per-folder"));
    QCOMPARE(w.parameters()->setValueText("camera_mode", "per-model"), QString());  // back as it was
    // The match panel's nearest-neighbour search, in words, the faster one by default.
    w.parameters()->showStage(w.project(), "match");
    auto* search = qobject_cast<QComboBox*>(w.parameters()->editorFor("nearest_neighbours"));
    QVERIFY(search);
    QCOMPARE(search->currentText(), QString("Automatic (the faster)"));
    QCOMPARE(search->itemText(search->findData(QString("approximate"))), QString("Approximate (very many features)"));
    // Opened, the folded rows keep their height (the panel scrolls in its dock): no label is cut.
    auto* more = w.parameters()->findChild<QToolButton*>("moreParameters");
    QVERIFY(more);
    more->setChecked(true);
    QTest::qWait(100);  // the layout requests of the rows just shown
    int rows = 0;
    for (auto* f : w.parameters()->findChildren<QFormLayout*>())
      for (int r = 0; r < f->rowCount(); ++r) {
        auto* item = f->itemAt(r, QFormLayout::LabelRole);
        auto* label = item ? qobject_cast<QLabel*>(item->widget()) : nullptr;
        if (!label || !label->isVisible()) continue;
        ++rows;
        QVERIFY2(label->height() >= label->heightForWidth(label->width()),
                 (label->text().toStdString() + ": " + std::to_string(label->height()) + " px for " +
                  std::to_string(label->heightForWidth(label->width())))
                     .c_str());
      }
    QCOMPARE(rows, 13);  // the match stage's rows: 3 basic, 10 folded
    saveShot(w.grab().toImage(), "main_window_match.png");
    saveShot(w.parameters()->grab().toImage(), "match_panel.png");
    QVERIFY(w.closeProject());
  }

  // Where the work runs: this computer or a Slurm cluster, in words, saved where the CLI reads it.
  void executorSettingsAreSavedInTheProject() {
    // A cluster run left its job's record (the window that submitted it was closed): reopening says so.
    fs::create_directories(project_ / "tasks" / "features");
    writeTextAtomic(project_ / "tasks" / "features" / "slurm_job", "4242 0123456789abcdef\n");
    fs::create_directories(project_ / "tasks" / "texture.pages");
    writeTextAtomic(project_ / "tasks" / "texture.pages" / "slurm_job", "4243 0123456789abcdef\n");
    fs::create_directories(project_ / "tasks" / "dense.fusion");
    writeTextAtomic(project_ / "tasks" / "dense.fusion" / "slurm_job", "4244 0123456789abcdef\n");
    MainWindow w;
    w.resize(1200, 800);
    w.show();
    QVERIFY(w.openProject(QString::fromStdString(project_.string())));
    // In words: the stages' titles and the phase, not the plans' names.
    QVERIFY2(w.statusText().contains("Detect features (Slurm job 4242)") && w.statusText().contains("Run follows those jobs"),
             qPrintable(w.statusText()));
    QVERIFY2(w.statusText().contains("Texture: texture images (Slurm job 4243)") && !w.statusText().contains("texture.pages"),
             qPrintable(w.statusText()));
    QVERIFY2(w.statusText().contains("Dense cloud: one cloud from the depth maps (Slurm job 4244)"), qPrintable(w.statusText()));
    fs::remove_all(project_ / "tasks");
    auto* act = w.findChild<QAction*>("executorSettings");
    QVERIFY(act);
    act->trigger();
    ui::ParameterPanel* panel = w.parameters();
    QVERIFY(panel->showingExecutor());
    auto* where = qobject_cast<QComboBox*>(panel->editorFor("type"));
    QVERIFY(where);
    QCOMPARE(where->currentText(), QString("This computer"));
    QCOMPARE(panel->labelFor("cpus"), QString("Cores per job"));
    QVERIFY(!panel->editorFor("cpus")->isEnabled());  // the cluster's settings wait until it is chosen
    QVERIFY(panel->editorFor("cpus")->toolTip().contains("slurm.cpus"));
    QCOMPARE(panel->setExecutorType("slurm"), QString());
    QVERIFY(panel->editorFor("cpus")->isEnabled());
    // This machine may or may not have Slurm's client: either way the note says what happens.
    const QString note = panel->executorNote();
    QVERIFY2(note.contains("sbatch was not found") || note.contains("job arrays"), qPrintable(note));
    const QString why = panel->setValueText("cpus", "0");
    QVERIFY2(why.contains("between"), qPrintable(why));
    QCOMPARE(panel->setValueText("cpus", "4"), QString());
    QCOMPARE(panel->setValueText("partition", "long"), QString());
    QCoreApplication::processEvents();
    saveShot(panel->grab().toImage(), "executor_panel.png");
    auto j = nlohmann::json::parse(readTextFile(project_ / "project.json"));
    QCOMPARE(j["executor"]["type"].get<std::string>(), std::string("slurm"));
    QCOMPARE(j["executor"]["slurm"]["cpus"].get<int>(), 4);
    QCOMPARE(j["executor"]["slurm"]["partition"].get<std::string>(), std::string("long"));
    // Back to this computer: the cluster's settings are kept for next time, not used.
    QCOMPARE(panel->setExecutorType("local"), QString());
    j = nlohmann::json::parse(readTextFile(project_ / "project.json"));
    QVERIFY(j["executor"].value("type", "local") == "local");
    QCOMPARE(j["executor"]["slurm"]["cpus"].get<int>(), 4);
    // Selecting a stage shows its parameters again.
    w.parameters()->showStage(w.project(), "features");
    QVERIFY(!panel->showingExecutor());
    QVERIFY(panel->editorFor("max_features"));
    QVERIFY(w.closeProject());
  }

  void offscreenRenderMatchesViewport() {
    fs::path temple = requireDataset("middlebury_temple_sparse_ring");
    if (temple.empty()) {
      if (inCI()) QFAIL("middlebury_temple_sparse_ring missing (required in CI)");
      QSKIP("middlebury_temple_sparse_ring not found (set PARALLAX_DATASETS)");
    }
    const fs::path proj = dir_->path() / "temple";
    runAll(temple, proj);
    MainWindow w;
    w.show();
    QVERIFY(w.openProject(QString::fromStdString(proj.string())));
    w.viewport()->vtkWidget()->setFixedSize(640, 480);
    QTest::qWait(300);
    w.viewport()->setView("iso");
    const QImage gui = w.viewport()->screenshot();
    QCOMPARE(gui.width(), 640);
    std::string out;
    const fs::path png = dir_->path() / "temple_offscreen.png";
    QCOMPARE(runCommand("env -u DISPLAY " + cliPath() + " render " + proj.string() + " --out " + png.string() +
                            " --view iso --size 640x480", &out), 0);
    const QImage off(QString::fromStdString(png.string()));
    QVERIFY(!off.isNull());
    saveShot(off, "temple_offscreen.png");
    saveShot(gui, "temple_viewport.png");
    const PixelStats a = stats(gui, kBackground), b = stats(off, kBackground);
    QVERIFY2(b.coverage > 0.01, qPrintable(QString("offscreen coverage %1").arg(b.coverage)));
    QVERIFY2(std::abs(a.coverage - b.coverage) < 0.35 * std::max(a.coverage, b.coverage),
             qPrintable(QString("coverage gui %1 offscreen %2").arg(a.coverage).arg(b.coverage)));
    QVERIFY2(std::abs(a.r - b.r) < 25 && std::abs(a.g - b.g) < 25 && std::abs(a.b - b.b) < 25,
             qPrintable(QString("mean colour gui %1 %2 %3 offscreen %4 %5 %6").arg(a.r).arg(a.g).arg(a.b).arg(b.r).arg(b.g).arg(b.b)));
  }

  void unregisteredPhotosAreNamedWithAReason() {
    fs::path kermit = requireDataset("bundler_kermit"), temple = requireDataset("middlebury_temple_sparse_ring");
    if (kermit.empty() || temple.empty()) {
      if (inCI()) QFAIL("bundler_kermit / middlebury_temple_sparse_ring missing (required in CI)");
      QSKIP("data sets not found (set PARALLAX_DATASETS)");
    }
    // Temple photos plus two unrelated kermit photos: those two cannot join the temple's model.
    const fs::path imgs = dir_->path() / "mixed";
    fs::create_directories(imgs);
    for (const auto& e : fs::directory_iterator(temple))
      if (e.path().extension() == ".png") fs::copy_file(e.path(), imgs / e.path().filename());
    fs::copy_file(kermit / "kermit000.jpg", imgs / "kermit000.jpg");
    fs::copy_file(kermit / "kermit001.jpg", imgs / "kermit001.jpg");
    MainWindow w;
    w.show();
    QVERIFY(w.createProject(QString::fromStdString(imgs.string()), QString::fromStdString((dir_->path() / "mixedp").string()), "balanced"));
    QSignalSpy spy(&w, &MainWindow::runFinished);
    // Through structure from motion only: what is checked is said there, and dense, mesh and texture
    // of 18 photos took this test past Qt's 5-minute limit on a slow machine.
    w.runStages({"import", "features", "match", "sfm"});
    QVERIFY(spy.wait(600000));
    QVERIFY(w.tree()->item("sfm")->text(1).startsWith("16 / 18 registered"));
    QVERIFY2(w.statusText().contains("2 photo(s) not registered"), qPrintable(w.statusText()));
    QTest::qWait(50);  // queued log lines
    const QString log = w.logText();
    QVERIFY2(log.contains("could not be placed: kermit000.jpg, kermit001.jpg"), qPrintable(log.right(600)));
    QVERIFY(log.contains("too little overlap"));
  }

  // A stereo-rig project (six KITTI frames): Run all makes the cloud with stereo-rig (dense is not
  // shown and not run), the tree item carries the per-step table, and the viewport shows the cloud.
  void stereoRigProjectShowsItsStageTableAndCloud() {
    const fs::path k = requireDataset("kitti_odometry_06_stereo");
    if (k.empty()) {
      if (inCI()) QFAIL("kitti_odometry_06_stereo missing (required in CI)");
      QSKIP("kitti_odometry_06_stereo not found (set PARALLAX_DATASETS)");
    }
    const fs::path seq = dir_->path() / "kitti6";
    copyKittiFrames(k, seq, 6);
    Pipeline pipeline;
    Project p = Project::create(seq / "project", seq / "l");
    importStereoSequence(pipeline, p, readStereoSequence(seq / "l", seq / "r", seq / "calib.txt", seq / "poses.txt"), Progress());
    MainWindow w;
    w.show();
    QVERIFY(w.openProject(QString::fromStdString((seq / "project").string())));
    QVERIFY(!w.tree()->item("stereo")->isHidden());
    QVERIFY(w.tree()->item("dense")->isHidden());
    QSignalSpy spy(&w, &MainWindow::runFinished);
    w.runStages({"stereo-rig", "dense"}, false);
    QVERIFY(spy.wait(120000));
    QCOMPARE(spy.first().at(1).toBool(), false);  // not cancelled
    const Project done = Project::open(seq / "project");
    QVERIFY(done.stages.count("stereo-rig") && done.stages.at("stereo-rig").status == "done");
    QVERIFY(!done.stages.count("dense") || done.stages.at("dense").status == "never");
    QTreeWidgetItem* item = w.tree()->item("stereo");
    QVERIFY2(item->text(1).contains("from 6 keyframes"), qPrintable(item->text(1)));
    QCOMPARE(item->childCount(), 5);
    QVERIFY2(item->child(1)->text(0).contains("agree in 3D") && item->child(1)->text(1).contains("%"), qPrintable(item->child(1)->text(1)));
    w.tree()->setCurrentItem(item);
    w.viewport()->vtkWidget()->setFixedSize(640, 480);
    w.viewport()->setView("iso");
    QTest::qWait(200);
    const QImage shot = w.viewport()->screenshot();
    saveShot(w.grab().toImage(), "stereo_rig.png");
    const PixelStats st = stats(shot, kBackground);
    std::cout << "[ MEASURED ] stereo rig cloud (6 KITTI frames): coverage " << st.coverage << "\n";
    QVERIFY2(st.coverage > 0.03, qPrintable(QString("coverage %1").arg(st.coverage)));
  }

  // Issue 35: a box typed into the Region panel's fields (around the sparse cloud's middle 80 %,
  // along each axis), run: the cloud lies in it, the box drawn; undo brings back every point kept
  // and no box, redo the box; the box survives reopening the project. A project of its own: the
  // tests before change the shared one's features.
  void regionFromItsFieldsCropsTheCloud() {
    const fs::path project = dir_->path() / "region";
    runAll(images_, project, {}, "fast", "sfm");
    const OrientedBox middle = sparseMiddleBox(project, 0.1);
    const Eigen::Vector3d centre = middle.centre, size = middle.size;
    // One photo with a mask that leaves its left half out (as import.masks records it).
    int masked_id = -1;
    {
      Project p = Project::open(project);
      ProjectImage& im = p.images.front();
      cv::Mat mask(im.height, im.width, CV_8U, cv::Scalar(255));
      mask(cv::Rect(0, 0, im.width / 2, im.height)) = 0;
      im.mask = (dir_->path() / "left_half_mask.png").string();
      writeImage(im.mask, mask);
      masked_id = im.image_id;
      p.save();
    }
    {
      MainWindow w;
      w.resize(1400, 900);
      w.show();
      QVERIFY(QTest::qWaitForWindowExposed(&w));
      QVERIFY(w.openProject(QString::fromStdString(project.string())));
      // The image browser shows the mask: what it leaves out darkened, said in the caption.
      w.showImagesTab();
      w.images()->showImage(masked_id);
      QTest::qWait(50);
      QVERIFY2(std::abs(w.images()->maskedShare() - 0.5) < 0.01 && w.images()->caption().contains("mask"), qPrintable(w.images()->caption()));
      const QImage shown = w.images()->currentPicture();
      const PixelStats left = stats(shown.copy(0, 0, shown.width() / 2, shown.height()), QColor(0, 0, 0));
      const PixelStats right = stats(shown.copy(shown.width() / 2, 0, shown.width() / 2, shown.height()), QColor(0, 0, 0));
      std::cout << "[ MEASURED ] masked photo in the browser: left (masked) mean " << left.r + left.g + left.b << ", right "
                << right.r + right.g + right.b << "\n";
      QVERIFY(left.r + left.g + left.b < 0.6 * (right.r + right.g + right.b));
      saveShot(w.grab().toImage(), "image_browser_mask.png");
      w.show3DTab();
      ui::RegionPanel* panel = w.regionPanel();
      QCOMPARE(panel->modeBox()->currentData().toString(), QString("off"));
      QVERIFY(!w.viewport()->scene().regionActor());
      panel->modeBox()->setCurrentIndex(panel->modeBox()->findData("box"));
      QMetaObject::invokeMethod(panel->modeBox(), "activated", Q_ARG(int, panel->modeBox()->currentIndex()));
      QVERIFY(panel->applyButton()->isEnabled());
      for (int k = 0; k < 3; ++k) {
        panel->centre(k)->setValue(centre[k]);
        panel->size(k)->setValue(size[k]);
      }
      QTest::mouseClick(panel->applyButton(), Qt::LeftButton);
      QVERIFY(w.viewport()->scene().regionActor());
      QVERIFY(fs::exists(project / "roi.json"));
      QSignalSpy spy(&w, &MainWindow::runFinished);
      w.runStages({"dense"});
      QVERIFY(spy.wait(300000));
      QVERIFY2(spy.takeFirst().at(0).toBool(), qPrintable(w.lastMessage()));
      const PointCloud kept = readCloudPly(project / "dense" / "fused.ply");
      const OrientedBox box = OrientedBox::fromJson(readJsonFile(project / "roi.json", "roi"), "roi.json");
      size_t outside = 0;
      for (const auto& x : kept.xyz) outside += !box.contains(x.cast<double>());
      const double pixels_outside = Project::open(project).stages.at("dense").summary["pixels"]["total"]["outside"].get<double>();
      w.tree()->setCurrentItem(w.tree()->item("dense"));
      w.viewport()->setView("iso");
      panel->parentWidget()->raise();  // its dock, tabbed with the holes'
      QTest::qWait(200);
      saveShot(w.grab().toImage(), "region_box.png");
      std::cout << "[ MEASURED ] region typed into the fields: " << kept.size() << " points, " << outside << " outside the box; "
                << pixels_outside << " % of the pixels outside it\n";
      QCOMPARE(outside, size_t(0));
      QVERIFY(kept.size() > 1000);
      QVERIFY(pixels_outside > 20);
      // Undo: every point kept again (the stage's setting), no box drawn; redo: the box again.
      w.undo();
      QCOMPARE(Project::open(project).stages.at("dense").params.value("roi", std::string()), std::string("off"));
      QVERIFY(!w.viewport()->scene().regionActor());
      QCOMPARE(panel->modeBox()->currentData().toString(), QString("off"));
      w.redo();
      QVERIFY(w.viewport()->scene().regionActor());
    }
    // Reopened: the box set by hand, in the fields as it was typed.
    MainWindow again;
    again.show();
    QVERIFY(again.openProject(QString::fromStdString(project.string())));
    QCOMPARE(again.regionPanel()->modeBox()->currentData().toString(), QString("box"));
    for (int k = 0; k < 3; ++k) QVERIFY(std::abs(again.regionPanel()->centre(k)->value() - centre[k]) < 1e-3);
    QVERIFY(again.viewport()->scene().regionActor());
    again.regionPanel()->parentWidget()->raise();
    saveShot(again.regionPanel()->grab().toImage(), "region_panel.png");
    // A box of no size cannot be typed: the fields stop at a small positive size.
    again.regionPanel()->size(0)->setValue(0.0);
    QVERIFY(again.regionPanel()->size(0)->value() > 0);
  }

  // A mouse drag on the box's handle in the 3D view moves that side of the box; undo puts it back.
  void regionDraggedByItsHandle() {
    const fs::path project = dir_->path() / "region_drag";
    runAll(images_, project, {}, "fast", "sfm");
    MainWindow w;
    w.resize(1400, 900);
    w.show();
    QVERIFY(QTest::qWaitForWindowExposed(&w));
    QVERIFY(w.openProject(QString::fromStdString(project.string())));
    w.show3DTab();
    ui::RegionPanel* panel = w.regionPanel();
    QVERIFY(!panel->dragButton()->isEnabled());  // no box yet: nothing to drag
    const OrientedBox start = sparseMiddleBox(project, 0.25);  // around the sparse cloud's middle half
    w.setRegion("box", start);
    QVERIFY(panel->dragButton()->isEnabled());
    panel->dragButton()->setChecked(true);
    QVERIFY(w.viewport()->boxHandles());
    w.viewport()->setView("iso");
    QTest::qWait(100);
    // Press on the +x side's handle and drag along the box's x axis as the screen shows it.
    const ui::BoxHandles* handles = w.viewport()->handles();
    const Eigen::Vector3d from = handles->faceHandle(0, +1);
    QPoint a, b;
    QVERIFY(w.viewport()->widgetPointOf(from, a));
    QVERIFY(w.viewport()->widgetPointOf(from + 0.5 * start.size.x() * start.axes.row(0).transpose(), b));
    QWidget* gl = w.viewport()->vtkWidget();
    const auto send = [gl](QEvent::Type type, const QPoint& at, Qt::MouseButtons held) {
      QMouseEvent ev(type, at, gl->mapToGlobal(at), Qt::LeftButton, held, Qt::NoModifier);
      QApplication::sendEvent(gl, &ev);
    };
    send(QEvent::MouseButtonPress, a, Qt::LeftButton);
    for (int k = 1; k <= 10; ++k) send(QEvent::MouseMove, a + (b - a) * k / 10, Qt::LeftButton);
    send(QEvent::MouseButtonRelease, b, Qt::NoButton);
    QTest::qWait(50);
    QVERIFY(fs::exists(project / "roi.json"));
    const OrientedBox dragged = OrientedBox::fromJson(readJsonFile(project / "roi.json", "roi"), "roi.json");
    std::cout << "[ MEASURED ] box dragged by its +x handle (" << (b - a).manhattanLength() << " px): size "
              << dragged.size.transpose() << ", centre " << dragged.centre.transpose() << " (was " << start.size.transpose() << ", "
              << start.centre.transpose() << ")\n";
    // The +x side moved out (VTK moves it by the mouse's motion along the side's normal, so less than
    // the screen shows where the axis points away) and only that side: the centre went half as far.
    const double grown = dragged.size.x() - start.size.x(), moved = (dragged.centre - start.centre).dot(start.axes.row(0));
    QVERIFY2(grown > 0.1 * start.size.x(), "the drag did not move the box's side");
    QVERIFY(std::abs(moved - 0.5 * grown) < 0.05 * grown);
    for (int k = 1; k < 3; ++k) QVERIFY(std::abs(dragged.size[k] - start.size[k]) < 1e-3 * start.size[k]);
    QVERIFY(std::abs(panel->size(0)->value() - dragged.size.x()) < 1e-3);  // the fields follow
    saveShot(w.grab().toImage(), "region_handles.png");
    w.undo();
    const OrientedBox back = OrientedBox::fromJson(readJsonFile(project / "roi.json", "roi"), "roi.json");
    QVERIFY((back.size - start.size).norm() < 1e-6 && (back.centre - start.centre).norm() < 1e-6);
    QVERIFY(std::abs(w.viewport()->handles()->box().size.x() - start.size.x()) < 1e-3 * start.size.x());
  }

  void cleanupTestCase() { dir_.reset(); }
};

int main(int argc, char** argv) {
  QSurfaceFormat::setDefaultFormat(QVTKOpenGLNativeWidget::defaultFormat());
  QApplication app(argc, argv);
  GuiTest t;
  return QTest::qExec(&t, argc, argv);
}

#include "test_main_window.moc"
