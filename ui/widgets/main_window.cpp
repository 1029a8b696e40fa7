#include "widgets/main_window.h"

#include <map>

#include <QAction>
#include <QApplication>
#include <QColorDialog>
#include <QDockWidget>
#include <QScrollArea>
#include <QElapsedTimer>
#include <QDoubleSpinBox>
#include <QFileDialog>
#include <QLabel>
#include <QMenuBar>
#include <QMessageBox>
#include <QPlainTextEdit>
#include <QProgressBar>
#include <QPushButton>
#include <QSettings>
#include <QStatusBar>
#include <QTabWidget>
#include <QToolBar>
#include <QUndoStack>
#include <QComboBox>
#include <QProcess>
#include <QStandardPaths>

#include "base/atomic_file.h"
#include "base/error.h"
#include "base/log.h"
#include "pipeline/executor.h"
#include "io/model_io.h"
#include "scene/scene_builder.h"
#include "pipeline/hole_edits.h"
#include "scene/hole_list.h"
#include "tasks/task_record.h"
#include "widgets/export_dialog.h"
#include "widgets/hole_commands.h"
#include "widgets/holes_panel.h"
#include "widgets/image_browser.h"
#include "widgets/new_project_dialog.h"
#include "widgets/parameter_panel.h"
#include "widgets/project_tree.h"
#include "widgets/region_command.h"
#include "widgets/region_panel.h"
#include "widgets/stage_runner.h"
#include "widgets/viewport.h"

namespace parallax::ui {

MainWindow::MainWindow(QWidget* parent) : QMainWindow(parent) {
  setWindowTitle("Parallax");
  setWindowIcon(QIcon(":/icons/parallax.svg"));
  resize(1280, 800);

  tabs_ = new QTabWidget(this);
  viewport_ = new Viewport(tabs_);
  browser_ = new ImageBrowser(tabs_);
  tabs_->addTab(viewport_, tr("3D view"));
  tabs_->addTab(browser_, tr("Images"));
  setCentralWidget(tabs_);
  createDocks();
  undo_ = new QUndoStack(this);
  createStatusBar();
  runner_ = new StageRunner(pipeline_, this);
  connectRunner();
  connectPanels();
  // The core's log goes into the log dock (from any thread).
  setLogSink([this](LogLevel level, const std::string& msg) {
    const QString line = QString::fromStdString((level >= LogLevel::Warning ? "warning: " : "") + msg);
    QMetaObject::invokeMethod(this, [this, line] { appendLog(line); }, Qt::QueuedConnection);
  });
  buildMenus();
  refresh();
}

namespace {
// A dock named for the layout QSettings keeps, holding the widget that make() builds inside it.
template <class Make>
QDockWidget* addDock(QMainWindow* window, const QString& title, const char* name, Qt::DockWidgetArea area, Make make) {
  auto* dock = new QDockWidget(title, window);
  dock->setObjectName(name);
  dock->setWidget(make(dock));
  window->addDockWidget(area, dock);
  return dock;
}
}  // namespace

void MainWindow::createDocks() {
  addDock(this, tr("Project"), "projectDock", Qt::LeftDockWidgetArea, [&](QWidget* dock) { return tree_ = new ProjectTree(dock); });
  // Scrolled: with "More" open a stage has up to 20 rows, which the dock's 300 px would squeeze
  // until the two-line labels were cut.
  QDockWidget* paramDock = addDock(this, tr("Parameters"), "parameterDock", Qt::RightDockWidgetArea, [&](QWidget* dock) {
    auto* scroll = new QScrollArea(dock);
    scroll->setWidgetResizable(true);
    scroll->setFrameShape(QFrame::NoFrame);
    scroll->setHorizontalScrollBarPolicy(Qt::ScrollBarAlwaysOff);
    params_ = new ParameterPanel(pipeline_, scroll);
    scroll->setWidget(params_);
    return scroll;
  });
  QDockWidget* holesDock = addDock(this, tr("Holes"), "holesDock", Qt::RightDockWidgetArea,
                                   [&](QWidget* dock) { return holes_panel_ = new HolesPanel(dock); });
  QDockWidget* regionDock = addDock(this, tr("Region"), "regionDock", Qt::RightDockWidgetArea,
                                    [&](QWidget* dock) { return region_panel_ = new RegionPanel(dock); });
  tabifyDockWidget(holesDock, regionDock);
  holesDock->raise();
  QDockWidget* logDock = addDock(this, tr("Log"), "logDock", Qt::BottomDockWidgetArea, [&](QWidget* dock) {
    log_ = new QPlainTextEdit(dock);
    log_->setReadOnly(true);
    log_->setMaximumBlockCount(5000);
    return log_;
  });
  // The 3D view gets the height; the log a few lines, the holes table more than the parameters need.
  resizeDocks({logDock}, {130}, Qt::Vertical);
  resizeDocks({paramDock, holesDock}, {300, 360}, Qt::Vertical);
}

void MainWindow::createStatusBar() {
  status_ = new QLabel(tr("No project: File > New project"), this);
  progress_ = new QProgressBar(this);
  progress_->setRange(0, 1000);
  progress_->setMaximumWidth(200);
  progress_->setVisible(false);
  progress_->setToolTip(tr("This stage"));
  overall_ = new QProgressBar(this);
  overall_->setObjectName("overallProgress");
  overall_->setRange(0, 1000);
  overall_->setMaximumWidth(320);
  overall_->setVisible(false);
  overall_->setToolTip(tr("The whole run"));
  clock_.start();
  cancel_ = new QPushButton(tr("Cancel"), this);
  cancel_->setObjectName("cancelButton");
  cancel_->setEnabled(false);
  statusBar()->addWidget(status_, 1);
  statusBar()->addPermanentWidget(overall_);
  statusBar()->addPermanentWidget(progress_);
  statusBar()->addPermanentWidget(cancel_);
}

// The runner's progress, finished stages and saved project, mirrored in the window.
void MainWindow::connectRunner() {
  connect(cancel_, &QPushButton::clicked, this, &MainWindow::cancel);
  auto showOverall = [this] {
    const double left = estimate_.secondsLeft();
    overall_->setValue(static_cast<int>(estimate_.fraction() * 1000));
    QString eta = left < 0 ? tr("estimating time left") : left < 60 ? tr("about %1 s left").arg(std::max(1, int(left + 0.5)))
                                                                    : tr("about %1 min left").arg(int(left / 60 + 0.5));
    overall_->setFormat(tr("Stage %1 of %2 - %3").arg(estimate_.stageNumber()).arg(estimate_.stageCount()).arg(eta));
    emit overallProgress(estimate_.fraction(), left);
  };
  connect(runner_, &StageRunner::progress, this, [this, showOverall](QString stage, double f, QString msg) {
    progress_->setValue(static_cast<int>(f * 1000));
    status_->setText(stage + ": " + msg);
    estimate_.stageProgress(stage.toStdString(), f, clock_.elapsed() / 1000.0);
    showOverall();
  });
  connect(runner_, &StageRunner::stageDone, this, [this, showOverall](QString stage, double s, bool skipped) {
    estimate_.stageDone(stage.toStdString(), skipped, clock_.elapsed() / 1000.0);
    showOverall();
    appendLog(skipped ? tr("%1: up to date (skipped)").arg(stage) : tr("%1: done in %2 s").arg(stage).arg(s, 0, 'f', 1));
  });
  connect(runner_, &StageRunner::projectUpdated, this, [this](std::shared_ptr<Project> p) {
    // A finished stage: the project on disk was saved by the pipeline; mirror it.
    project_ = std::make_unique<Project>(*p);
    refresh();
  });
  connect(runner_, &StageRunner::finished, this, &MainWindow::runEnded);
}

void MainWindow::runEnded(bool ok, bool cancelled, const QString& message) {
  last_message_ = message;
  setBusyUi(false);
  progress_->setVisible(false);
  overall_->setVisible(false);
  cancel_->setEnabled(false);
  status_->setText(ok ? tr("Ready") : message);
  appendLog(ok ? tr("finished") : (cancelled ? message : tr("error: ") + message));
  if (project_ && !ok) {
    // The project on disk is as it was: reload it so the window shows the truth.
    try {
      project_ = std::make_unique<Project>(Project::open(project_->dir()));
    } catch (const std::exception&) {
    }
    refresh();
  }
  if (ok) explainUnregistered();
  if (export_pending_) {
    export_pending_ = false;
    if (ok && project_) {
      QStringList files;
      try {
        const auto j = nlohmann::json::parse(readTextFile(project_->exportDir() / "summary.json"));
        for (const auto& f : j.at("files")) files << QString::fromStdString(f.at("file").get<std::string>());
      } catch (const std::exception&) {
      }
      export_message_ = tr("Exported to %1: %2").arg(QString::fromStdString(project_->exportDir().string()), files.join(", "));
      appendLog(export_message_);
      status_->setText(export_message_);
      auto* box = new QMessageBox(QMessageBox::Information, tr("Export finished"), export_message_, QMessageBox::Ok, this);
      box->setObjectName("exportDone");
      box->setAttribute(Qt::WA_DeleteOnClose);
      box->open();
    }
  }
  emit runFinished(ok, cancelled);
}

// The tree, the holes panel, the viewport and the parameters speak to each other.
void MainWindow::connectPanels() {
  connect(tree_, &ProjectTree::stageSelected, this, [this](QString stage) {
    params_->showStage(project_.get(), stage.toStdString());
  });
  connect(tree_, &ProjectTree::itemSelected, this, [this](QString key) { showItem(key); });
  connect(holes_panel_, &HolesPanel::holeHovered, viewport_, &Viewport::highlightHole);
  connect(holes_panel_, &HolesPanel::holeSelected, viewport_, &Viewport::flyToHole);
  connect(holes_panel_, &HolesPanel::fillRequested, this, &MainWindow::fillHoles);
  connect(region_panel_, &RegionPanel::regionRequested, this, &MainWindow::setRegion);
  connect(region_panel_, &RegionPanel::handlesToggled, viewport_, &Viewport::setBoxHandles);
  connect(viewport_, &Viewport::regionDragged, this, [this](const OrientedBox& box) {
    if (busy()) showRegion();  // the project stays as it is while a stage runs: the box goes back
    else setRegion("box", box);
  });
  connect(viewport_, &Viewport::holeClicked, this, [this](int id) {
    holes_panel_->selectHole(id);
    appendLog(tr("hole %1 selected").arg(id));
  });
  // Only the tree: a full refresh would rebuild the panel while its own editor is still emitting.
  connect(params_, &ParameterPanel::parametersChanged, this, [this](QString) { tree_->refresh(project_.get()); });
  connect(viewport_, &Viewport::cameraClicked, this, [this](int image_id) {
    tabs_->setCurrentWidget(browser_);
    browser_->showImage(image_id);
  });
}

MainWindow::~MainWindow() {
  runner_->cancel();
  runner_->wait();
  setLogSink(nullptr);
}

void MainWindow::buildMenus() {
  buildFileMenu();
  buildEditMenu();
  buildToolbar();
}

void MainWindow::buildFileMenu() {
  QMenu* file = menuBar()->addMenu(tr("&File"));
  QAction* newAct = file->addAction(tr("&New project..."), this, [this] {
    NewProjectDialog dlg(this);
    if (dlg.exec() != QDialog::Accepted) return;
    if (createProject(dlg.imagesDir(), dlg.projectDir(), dlg.preset())) runAll();
  });
  newAct->setShortcut(QKeySequence::New);
  QAction* openAct = file->addAction(tr("&Open project..."), this, [this] {
    const QString d = QFileDialog::getExistingDirectory(this, tr("Project folder"));
    if (!d.isEmpty()) openProject(d);
  });
  openAct->setShortcut(QKeySequence::Open);
  recent_menu_ = file->addMenu(tr("Recent projects"));
  updateRecentMenu();
  QAction* closeAct = file->addAction(tr("&Close project"), this, [this] { closeProject(); });
  closeAct->setToolTip(tr("Close the project, so that parallax-cli or another window may work on it"));
  file->addAction(tr("Save &screenshot..."), this, [this] {
    const QString f = QFileDialog::getSaveFileName(this, tr("Screenshot"), "view.png", "PNG (*.png)");
    if (!f.isEmpty() && !viewport_->saveScreenshot(f)) QMessageBox::warning(this, "Parallax", tr("Could not write %1").arg(f));
  });
  file->addSeparator();
  file->addAction(tr("&Export..."), this, [this] {
    if (!project_) return;
    ExportDialog dlg(pipeline_, *project_, this);
    if (dlg.exec() == QDialog::Accepted) exportModel(dlg.choices());
  })->setShortcut(QKeySequence(Qt::CTRL | Qt::Key_E));
  for (const auto& [program, label] : {std::pair<QString, QString>{"meshlab", tr("Open in MeshLab")}, {"blender", tr("Open in Blender")}}) {
    QAction* a = file->addAction(label, this, [this, program = program] {
      const QStringList cmd = openCommand(program);
      if (cmd.isEmpty()) {
        QMessageBox::information(this, "Parallax", tr("Export the model first (File > Export...)."));
        return;
      }
      if (!QProcess::startDetached(cmd.first(), cmd.mid(1)))
        QMessageBox::warning(this, "Parallax", tr("Could not start %1").arg(cmd.first()));
    });
    const bool installed = !QStandardPaths::findExecutable(program).isEmpty();
    a->setEnabled(installed);
    a->setToolTip(installed ? tr("Opens the exported model") : tr("%1 is not installed").arg(program));
  }
  file->addSeparator();
  file->addAction(tr("&Quit"), qApp, &QApplication::quit)->setShortcut(QKeySequence::Quit);
}

void MainWindow::buildEditMenu() {
  QMenu* edit = menuBar()->addMenu(tr("&Edit"));
  undo_act_ = edit->addAction(tr("Undo"), this, &MainWindow::undo);
  undo_act_->setShortcut(QKeySequence(Qt::CTRL | Qt::Key_Z));
  redo_act_ = edit->addAction(tr("Redo"), this, &MainWindow::redo);
  redo_act_->setShortcuts({QKeySequence(Qt::CTRL | Qt::SHIFT | Qt::Key_Z), QKeySequence(Qt::CTRL | Qt::Key_Y)});
  auto updateUndo = [this] {
    undo_act_->setEnabled(undo_->canUndo() && !busy());
    redo_act_->setEnabled(undo_->canRedo() && !busy());
    undo_act_->setText(undo_->canUndo() ? tr("Undo %1").arg(undo_->undoText()) : tr("Undo"));
    redo_act_->setText(undo_->canRedo() ? tr("Redo %1").arg(undo_->redoText()) : tr("Redo"));
  };
  edit->addSeparator();
  QAction* where = edit->addAction(tr("Where the work runs..."), this, [this] {
    if (!project_) {
      statusBar()->showMessage(tr("Open or create a project first: where its work runs is saved in it"), 5000);
      return;
    }
    params_->showExecutor(project_.get());
    if (auto* dock = findChild<QDockWidget*>("parameterDock")) {
      dock->show();
      dock->raise();
    }
  });
  where->setObjectName("executorSettings");
  where->setToolTip(tr("This computer, or a Slurm cluster's job arrays (its partition, cores, memory and time per job)"));
  connect(undo_, &QUndoStack::indexChanged, this, updateUndo);
  connect(undo_, &QUndoStack::cleanChanged, this, updateUndo);
  updateUndo();
  holes_panel_->setUndoActions(undo_act_, redo_act_);
}

void MainWindow::buildToolbar() {
  QToolBar* bar = addToolBar(tr("Run"));
  bar->setObjectName("runToolbar");
  QAction* runAct = bar->addAction(tr("Run all"), this, [this] { runAll(); });
  runAct->setObjectName("runAll");
  bar->addAction(tr("Run selected stage"), this, [this] {
    if (!params_->stage().empty()) runStages({QString::fromStdString(params_->stage())}, true);
  })->setToolTip(tr("Run the selected stage again, even when it is up to date"));
  bar->addAction(tr("Run from here"), this, [this] {
    if (params_->stage().empty()) return;
    QStringList from;
    bool on = false;
    for (const auto& n : pipeline_.stageNames()) {
      on = on || n == params_->stage();
      if (on) from << QString::fromStdString(n);
    }
    runStages(from, true);
  })->setToolTip(tr("Run the selected stage again and every stage after it"));
  bar->addSeparator();
  for (const char* v : {"front", "iso", "top"})
    bar->addAction(tr(v), this, [this, v] { viewport_->setView(v); });
  bar->addAction(tr("Fit"), this, [this] { viewport_->setView("iso"); });
  bar->addWidget(new QLabel(tr("  Point size "), bar));
  point_size_ = new QDoubleSpinBox(bar);
  point_size_->setRange(1, 20);
  point_size_->setValue(3);
  bar->addWidget(point_size_);
  connect(point_size_, QOverload<double>::of(&QDoubleSpinBox::valueChanged), viewport_, &Viewport::setPointSize);
  bar->addWidget(new QLabel(tr("  Surface "), bar));
  mode_box_ = new QComboBox(bar);
  mode_box_->setObjectName("surfaceMode");
  const std::pair<const char*, const char*> modes[] = {{"As photographed", "auto"}, {"Shaded", "shaded"},
                                                       {"Textured", "textured"}, {"Wireframe", "wireframe"},
                                                       {"Holes in red", "holes"}, {"Points only", "points"}};
  for (const auto& [label, mode] : modes) mode_box_->addItem(tr(label), QString(mode));
  mode_box_->setToolTip(tr("How the surface is drawn: with its photo texture, shaded, as a wireframe, with its open holes "
                           "in red (click near one to select it), or hidden to show the points"));
  bar->addWidget(mode_box_);
  connect(mode_box_, QOverload<int>::of(&QComboBox::activated), this,
          [this](int i) { viewport_->setMeshMode(mode_box_->itemData(i).toString()); });
  QAction* sparse = bar->addAction(tr("Sparse points"));
  sparse->setObjectName("sparseOnTop");
  sparse->setCheckable(true);
  sparse->setToolTip(tr("Draw the sparse cloud (the points structure from motion found) over the dense cloud or the mesh"));
  connect(sparse, &QAction::toggled, viewport_, &Viewport::setSparseShown);
  QAction* normals = bar->addAction(tr("Normals as colours"));
  normals->setObjectName("normalsAsColours");
  normals->setCheckable(true);
  normals->setToolTip(tr("Colour the dense points by the direction their surface faces, instead of the photos' colours"));
  connect(normals, &QAction::toggled, viewport_, &Viewport::setColourByNormal);
  QAction* cams = bar->addAction(tr("Cameras"));
  cams->setCheckable(true);
  cams->setChecked(true);
  connect(cams, &QAction::toggled, viewport_, &Viewport::setCamerasVisible);
  bar->addAction(tr("Background..."), this, [this] {
    const QColor c = QColorDialog::getColor(QColor(26, 28, 33), this, tr("Background"));
    if (c.isValid()) viewport_->setBackground(c);
  });
}

bool MainWindow::busy() const { return runner_->busy(); }

QString MainWindow::logText() const { return log_->toPlainText(); }
QString MainWindow::statusText() const { return status_->text(); }

void MainWindow::showImagesTab() { tabs_->setCurrentWidget(browser_); }
void MainWindow::show3DTab() { tabs_->setCurrentWidget(viewport_); }

void MainWindow::appendLog(const QString& line) { log_->appendPlainText(line); }

// A task plan's name in words: the stage's title, and for a stage of several phases which one
// ("dense.photometric" -> "Dense cloud: depth maps, first pass").
QString MainWindow::planInWords(const std::string& plan) const {
  const Stage* stage = pipeline_.find(planStage(plan));
  const QString title = stage ? QString::fromStdString(stage->schema().title) : QString::fromStdString(planStage(plan));
  const std::string phase = plan.find('.') == std::string::npos ? "" : plan.substr(plan.find('.') + 1);
  static const std::map<std::string, const char*> phases = {{"photometric", "depth maps, first pass"},
                                                             {"geometric", "depth maps, second pass"},
                                                             {"fusion", "one cloud from the depth maps"},
                                                             {"pmvs", "groups of photos"},
                                                             {"visibility", "what each photo sees"},
                                                             {"layout", "a photo per face, texture layout"},
                                                             {"pages", "texture images"}};
  if (phase.empty()) return title;
  const auto it = phases.find(phase);
  return tr("%1: %2").arg(title, it != phases.end() ? tr(it->second) : QString::fromStdString(phase));
}

bool MainWindow::openProject(const QString& dir) {
  try {
    if (!Project::exists(dir.toStdString())) Project::open(dir.toStdString());  // throws "not a Parallax project"
    ProjectLock lock = ProjectLock::acquire(dir.toStdString());
    project_ = std::make_unique<Project>(Project::open(dir.toStdString()));
    lock_ = std::move(lock);
  } catch (const std::exception& e) {
    QMessageBox::warning(this, "Parallax", QString::fromStdString(e.what()));
    last_message_ = QString::fromStdString(e.what());
    return false;
  }
  addRecent(QString::fromStdString(project_->dir().string()));
  browser_->setProject(project_.get());
  rebuildUndoStack();
  refresh();
  showSparse();
  status_->setText(tr("Project %1: %2 photo(s)").arg(QString::fromStdString(project_->dir().filename().string())).arg(project_->images.size()));
  // A cluster run whose window was closed: its jobs may still be queued or running.
  QStringList jobs;
  for (const auto& [plan, job] : recordedClusterJobs(*project_)) jobs << tr("%1 (Slurm job %2)").arg(planInWords(plan), QString::fromStdString(job));
  if (!jobs.isEmpty()) {
    status_->setText(tr("An earlier cluster run did not finish here: %1. Run follows those jobs if they are still in the queue.")
                         .arg(jobs.join(", ")));
    logInfo(status_->text().toStdString());
  }
  return true;
}

bool MainWindow::createProject(const QString& images_dir, const QString& project_dir, const QString& preset) {
  try {
    ensureWritableDir(project_dir.toStdString());
    ProjectLock lock = ProjectLock::acquire(project_dir.toStdString());
    if (Project::exists(project_dir.toStdString())) {
      project_ = std::make_unique<Project>(Project::open(project_dir.toStdString()));
      project_->setImageDir(images_dir.toStdString());
    } else {
      project_ = std::make_unique<Project>(Project::create(project_dir.toStdString(), images_dir.toStdString()));
    }
    project_->preset = presetName(presetFromName(preset.toStdString()));
    project_->save();
    lock_ = std::move(lock);
  } catch (const std::exception& e) {
    QMessageBox::warning(this, "Parallax", QString::fromStdString(e.what()));
    last_message_ = QString::fromStdString(e.what());
    return false;
  }
  addRecent(QString::fromStdString(project_->dir().string()));
  rebuildUndoStack();
  refresh();
  return true;
}

void MainWindow::runStages(const QStringList& stages_in, bool force) {
  if (!project_ || runner_->busy()) return;
  QStringList stages = stages_in;
  if (stages.isEmpty())
    for (const auto& n : pipeline_.stageNames()) stages << QString::fromStdString(n);
  // Stages this project does not use (dense in a stereo-rig project, stereo-rig elsewhere) are left out.
  for (int i = stages.size() - 1; i >= 0; --i)
    if (pipeline_.find(stages[i].toStdString()) && !pipeline_.applies(*project_, stages[i].toStdString())) stages.removeAt(i);
  if (stages.isEmpty()) return;
  progress_->setValue(0);
  progress_->setVisible(true);
  std::vector<std::string> names;
  for (const QString& st : stages) names.push_back(st.toStdString());
  estimate_.start(names, clock_.elapsed() / 1000.0);
  overall_->setValue(0);
  overall_->setFormat(tr("Stage 1 of %1").arg(stages.size()));
  overall_->setVisible(stages.size() > 1);
  cancel_->setEnabled(true);
  setBusyUi(true);
  status_->setText(tr("Running..."));
  runner_->start(*project_, stages, force);
}

void MainWindow::cancel() {
  runner_->cancel();
  status_->setText(tr("Cancelling..."));
}

bool MainWindow::closeProject() {
  if (busy()) return false;  // a stage is writing: cancel it first
  project_.reset();
  undo_->clear();
  viewport_->clear();
  lock_.release();
  refresh();
  return true;
}

void MainWindow::refresh() {
  tree_->refresh(project_.get());
  if (!project_) browser_->setProject(nullptr);
  setWindowTitle(project_ ? "Parallax - " + QString::fromStdString(project_->dir().filename().string()) : "Parallax");
  if (!project_) return;
  params_->showStage(project_.get(), params_->stage().empty() ? "features" : params_->stage());
  // Always hand over the current object (project_ is replaced after each stage); the browser only
  // re-decodes thumbnails when the photos changed.
  browser_->setProject(project_.get());
  showSparse();
  showRegion();
}

void MainWindow::showItem(const QString& key) {
  shown_item_ = key;
  if (!project_) return;
  auto it = project_->stages.find("sfm");
  if (it == project_->stages.end() || it->second.status == "never") {
    viewport_->clear();
    shown_model_.clear();
    holes_panel_->setHoles({});
    return;
  }
  namespace fs = std::filesystem;
  const fs::path textured = project_->textureDir() / "model.ply", filled = project_->meshDir() / "mesh_filled.ply",
                 raw = project_->meshDir() / "mesh.ply";
  // What the item holds: the sparse stages their cloud and cameras, dense its cloud, mesh the raw
  // surface, holes the repaired one with its rims; the rest (and no item) the most finished model.
  bool dense = true;
  fs::path mesh_file;
  QString mode = "auto";
  if (key == "images" || key == "cameras" || key == "features" || key == "match" || key == "sfm") {
    dense = false;
    mode = "points";
  } else if (key == "dense" || key == "stereo") {
    mode = "points";
  } else if (key == "mesh") {
    mesh_file = raw;
    mode = "shaded";
  } else if (key == "holes") {
    mesh_file = fs::exists(filled) ? filled : raw;
    mode = "holes";
  } else {
    for (const fs::path& f : {textured, filled, raw})
      if (fs::exists(f)) {
        mesh_file = f;
        break;
      }
  }
  HoleList holes;
  try {
    holes = readHoleList(project_->meshDir() / "holes.json");
  } catch (const std::exception& e) {
    appendLog(QString::fromStdString(e.what()));
  }
  holes_panel_->setHoles(holes);
  const std::string shown = key.toStdString() + "|" + mode.toStdString() + "|" + fileStamp(mesh_file) + "|" +
                            fileStamp(project_->sparseDir() / "images.txt") + "|" +
                            (dense ? fileStamp(project_->denseDir() / "fused.ply") : "") + "|" +
                            fileStamp(project_->meshDir() / "holes.json");
  if (shown == shown_model_) return;
  try {
    std::vector<Eigen::Vector3f> normals;
    std::optional<Eigen::Vector3d> up;
    const Reconstruction rec = loadSceneSource(dense ? project_->dir() : project_->sparseDir(), &normals, &up);
    std::shared_ptr<DisplayMesh> mesh;
    if (!mesh_file.empty() && fs::exists(mesh_file)) mesh = std::make_shared<DisplayMesh>(loadDisplayMesh(mesh_file));
    viewport_->showModel(rec, mesh, mesh ? mode : "points", normals, up);
    if (dense) viewport_->setSparseOverlay(readColmapText(project_->sparseDir()));
    viewport_->setHoles(holes);
    const int i = mode_box_->findData(mesh ? mode : "points");
    if (i >= 0) mode_box_->setCurrentIndex(i);
    shown_model_ = shown;
  } catch (const std::exception& e) {
    appendLog(QString::fromStdString(std::string("cannot show the model: ") + e.what()));
  }
}

void MainWindow::exportModel(const nlohmann::json& choices) {
  if (!project_ || busy()) return;
  const Stage* stage = pipeline_.find("export");
  auto& params = project_->stage("export").params;
  const Preset preset = presetFromName(project_->preset);
  for (auto it = choices.begin(); it != choices.end(); ++it) {
    const ParamSpec* spec = stage->schema().find(it.key());
    if (!spec || !spec->validate(it.value()).empty()) continue;
    if (it.value() == spec->presetValue(preset)) params.erase(it.key());
    else params[it.key()] = it.value();
  }
  project_->save();
  export_pending_ = true;
  export_message_.clear();
  runAll();
}

QStringList MainWindow::openCommand(const QString& program) const {
  if (!project_) return {};
  const QString exe = QStandardPaths::findExecutable(program);
  if (exe.isEmpty()) return {};
  const auto dir = project_->exportDir();
  auto path = [&](const char* name) { return QString::fromStdString((dir / name).string()); };
  if (program == "meshlab") {
    // Debian 12's MeshLab cannot read OBJ files (bug 1054006); its PLY carries the texture too.
    if (!std::filesystem::exists(dir / "model.ply")) return {};
    return {exe, path("model.ply")};
  }
  if (program == "blender") {
    const char* file = std::filesystem::exists(dir / "model.glb") ? "model.glb" : "model.obj";
    if (!std::filesystem::exists(dir / file)) return {};
    QString p = path(file);
    p.replace("\\", "\\\\").replace("'", "\\'");
    const QString import = QString(file).endsWith(".glb")
                               ? "bpy.ops.import_scene.gltf(filepath='" + p + "')"
                               : "bpy.ops.wm.obj_import(filepath='" + p + "')";
    // An empty scene, not the default cube, then the model.
    return {exe, "--python-expr", "import bpy; bpy.ops.wm.read_factory_settings(use_empty=True); " + import};
  }
  return {};
}

void MainWindow::setBusyUi(bool busy) {
  holes_panel_->setBusy(busy);
  region_panel_->setBusy(busy);
  undo_act_->setEnabled(!busy && undo_->canUndo());
  redo_act_->setEnabled(!busy && undo_->canRedo());
}

void MainWindow::fillHoles(const QList<int>& ids) {
  if (!project_ || busy() || ids.isEmpty()) return;
  std::vector<int> v(ids.begin(), ids.end());
  const auto dir = project_->dir();
  guarded([&] { undo_->push(new FillHolesCommand(dir, v, [this] { runStages({"holes"}); })); });
}

RegionState MainWindow::currentRegion() const {
  RegionState s;
  const auto it = project_->stages.find("dense");
  if (it != project_->stages.end()) s.roi = it->second.params.value("roi", std::string("off"));
  const std::filesystem::path hand = project_->dir() / "roi.json";
  if (s.roi == hand.string() && std::filesystem::exists(hand)) s.box = readTextFile(hand);
  return s;
}

void MainWindow::setRegion(const QString& mode, const OrientedBox& box) {
  if (!project_ || busy()) return;
  RegionState after;
  if (mode == "box") {
    after.roi = (project_->dir() / "roi.json").string();
    after.box = box.toJson().dump(2) + "\n";
  } else {
    after.roi = mode.toStdString();
  }
  const RegionState before = currentRegion();
  if (after == before) return;
  guarded([&] { undo_->push(new SetRegionCommand(before, after, [this](const RegionState& s) { applyRegion(s); })); });
}

void MainWindow::applyRegion(const RegionState& state) {
  if (!project_) return;
  if (!state.box.empty()) {
    OrientedBox::fromJson(nlohmann::json::parse(state.box), "the region's box");  // no size, no rotation: refused unwritten
    writeTextAtomic(project_->dir() / "roi.json", state.box);
  }
  project_->stage("dense").params["roi"] = state.roi;
  project_->save();
  tree_->refresh(project_.get());
  params_->showStage(project_.get(), params_->stage().empty() ? "features" : params_->stage());
  showRegion();
  status_->setText(state.roi == "off" ? tr("Every dense point is kept; run to make the cloud again")
                                      : tr("The dense stage keeps the region; run to make the cloud again"));
}

// The region in the panel and the 3D view: the box set by hand, or the automatic one once the
// dense stage has estimated it.
void MainWindow::showRegion() {
  if (!project_) {
    region_panel_->showRegion("off", std::nullopt);
    viewport_->showRegion(nullptr);
    return;
  }
  const RegionState s = currentRegion();
  std::optional<OrientedBox> box;
  QString mode = QString::fromStdString(s.roi);
  try {
    if (s.roi != "off" && s.roi != "auto") {
      mode = "box";
      box = OrientedBox::fromJson(readJsonFile(s.roi, "region of interest"), s.roi);
    } else if (s.roi == "auto" && std::filesystem::exists(project_->denseDir() / "roi.json")) {
      box = OrientedBox::fromJson(readJsonFile(project_->denseDir() / "roi.json", "region of interest"), "dense/roi.json");
    }
  } catch (const std::exception& e) {
    appendLog(QString::fromStdString(e.what()));
  }
  region_panel_->showRegion(mode, box);
  viewport_->showRegion(box ? &*box : nullptr);
}

void MainWindow::undo() {
  if (!busy() && undo_->canUndo()) guarded([this] { undo_->undo(); });
}

void MainWindow::redo() {
  if (!busy() && undo_->canRedo()) guarded([this] { undo_->redo(); });
}

void MainWindow::guarded(const std::function<void()>& edit) {
  // An edit of the project that cannot be written (a full disk, a read-only folder) is said, not fatal.
  try {
    edit();
  } catch (const std::exception& e) {
    QMessageBox::warning(this, "Parallax", QString::fromStdString(e.what()));
  }
}

void MainWindow::rebuildUndoStack() {
  // The stack is a view of mesh/hole_edits.json: one command per fill already recorded.
  undo_->clear();
  if (!project_) return;
  try {
    for (const HoleEdit& e : readHoleEdits(*project_))
      undo_->push(new FillHolesCommand(project_->dir(), {e.hole}, [this] { runStages({"holes"}); }, true));
  } catch (const std::exception& e) {
    appendLog(QString::fromStdString(e.what()));
  }
}

void MainWindow::explainUnregistered() {
  if (!project_) return;
  auto it = project_->stages.find("sfm");
  if (it == project_->stages.end()) return;
  const auto& s = it->second.summary;
  if (!s.contains("unregistered") || s["unregistered"].empty()) return;
  QStringList names;
  for (const auto& n : s["unregistered"]) names << QString::fromStdString(n.get<std::string>());
  QString why = tr("These photos could not be placed: %1.\n\nUsually this means too little overlap with the other "
                   "photos (take more pictures in between), motion blur, or a plain surface without texture.")
                    .arg(names.join(", "));
  bool no_focal = false;
  for (const auto& im : project_->images) no_focal |= im.usable() && im.focal_source.rfind("guess", 0) == 0;
  if (no_focal) why += tr(" The photos carry no focal length (EXIF), which makes it harder.");
  appendLog(why);
  status_->setText(tr("%1 photo(s) not registered - see the log").arg(names.size()));
}

void MainWindow::addRecent(const QString& dir) {
  QSettings settings("Parallax", "Parallax");
  QStringList recent = settings.value("recentProjects").toStringList();
  recent.removeAll(dir);
  recent.prepend(dir);
  while (recent.size() > 8) recent.removeLast();
  settings.setValue("recentProjects", recent);
  updateRecentMenu();
}

void MainWindow::updateRecentMenu() {
  if (!recent_menu_) return;
  recent_menu_->clear();
  QSettings settings("Parallax", "Parallax");
  for (const QString& d : settings.value("recentProjects").toStringList())
    recent_menu_->addAction(d, this, [this, d] { openProject(d); });
}

}  // namespace parallax::ui
