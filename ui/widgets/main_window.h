#pragma once
// The main window: project tree, 3D viewport and image browser, the selected stage's parameter
// panel, a log dock, and a status bar with progress and Cancel. Stages run off the UI thread.
#include "project/project_lock.h"
#include <QElapsedTimer>
#include <QMainWindow>
#include <functional>
#include <memory>

#include "pipeline/pipeline.h"
#include "scene/oriented_box.h"
#include "widgets/run_estimate.h"

class QLabel;
class QPlainTextEdit;
class QProgressBar;
class QPushButton;
class QTabWidget;
class QDoubleSpinBox;
class QComboBox;
class QUndoStack;
class QAction;

namespace parallax::ui {

class ProjectTree;
class ParameterPanel;
class Viewport;
class ImageBrowser;
class StageRunner;
class HolesPanel;
class RegionPanel;
struct RegionState;

class MainWindow : public QMainWindow {
  Q_OBJECT
 public:
  explicit MainWindow(QWidget* parent = nullptr);
  ~MainWindow() override;

  // The same operations the menus and buttons perform (tests drive these directly).
  bool openProject(const QString& dir);
  // Closes the project and releases its lock; false while a stage runs.
  bool closeProject();
  bool createProject(const QString& images_dir, const QString& project_dir, const QString& preset);
  void runStages(const QStringList& stages, bool force = false);
  void runAll() { runStages({}); }
  void cancel();
  bool busy() const;

  Project* project() { return project_.get(); }
  ProjectTree* tree() const { return tree_; }
  ParameterPanel* parameters() const { return params_; }
  Viewport* viewport() const { return viewport_; }
  ImageBrowser* images() const { return browser_; }
  QString lastMessage() const { return last_message_; }
  QString logText() const;
  QString statusText() const;
  void showImagesTab();
  void show3DTab();
  HolesPanel* holesPanel() const { return holes_panel_; }
  RegionPanel* regionPanel() const { return region_panel_; }
  // Sets the region of interest (mode off | auto | box) as an undoable edit of the project.
  void setRegion(const QString& mode, const OrientedBox& box);
  QUndoStack* undoStack() const { return undo_; }
  // Manual hole repair: records the fills as one undoable edit and reruns the holes stage.
  void fillHoles(const QList<int>& ids);
  void undo();
  void redo();
  // Export: the formats chosen ({"obj": true, ...}) go into the project's export parameters, then
  // every stage still to run runs; when done, a message names the folder and files.
  void exportModel(const nlohmann::json& choices);
  QString lastExportMessage() const { return export_message_; }
  // The command that opens the exported model in "meshlab" or "blender": program first, then its
  // arguments; empty when the program is not installed or nothing is exported yet.
  QStringList openCommand(const QString& program) const;
  // Shows what a tree item holds ("dense", "mesh", "holes", "texture", ...; "" = the most finished).
  void showItem(const QString& key);
  QString shownItem() const { return shown_item_; }

 signals:
  void runFinished(bool ok, bool cancelled);
  // The whole run's progress (0..1) and the estimated seconds left (< 0: not known yet).
  void overallProgress(double fraction, double seconds_left);

 private:
  void createDocks();
  void createStatusBar();
  void connectRunner();
  void connectPanels();
  void runEnded(bool ok, bool cancelled, const QString& message);
  void buildMenus();
  void buildFileMenu();
  void buildEditMenu();
  void buildToolbar();
  void refresh();
  void showSparse() { showItem(shown_item_); }
  void rebuildUndoStack();
  RegionState currentRegion() const;
  void applyRegion(const RegionState& state);
  void showRegion();
  void guarded(const std::function<void()>& edit);
  void setBusyUi(bool busy);
  void explainUnregistered();
  void appendLog(const QString& line);
  void addRecent(const QString& dir);
  void updateRecentMenu();
  QString planInWords(const std::string& plan) const;

  Pipeline pipeline_;
  std::unique_ptr<Project> project_;
  ProjectLock lock_;  // held while the project is open: one writer per project
  ProjectTree* tree_;
  ParameterPanel* params_;
  Viewport* viewport_;
  ImageBrowser* browser_;
  QTabWidget* tabs_;
  QPlainTextEdit* log_;
  QProgressBar* progress_;
  QProgressBar* overall_;
  RunEstimate estimate_;
  QElapsedTimer clock_;
  QLabel* status_;
  QPushButton* cancel_;
  QDoubleSpinBox* point_size_;
  StageRunner* runner_;
  class QMenu* recent_menu_ = nullptr;
  QString last_message_;
  std::string shown_model_;  // what the viewport shows: item and the files' fingerprints
  QString shown_item_;       // the tree item whose content the viewport shows ("": the most finished)
  HolesPanel* holes_panel_;
  RegionPanel* region_panel_;
  QUndoStack* undo_;
  QAction* undo_act_ = nullptr;
  QAction* redo_act_ = nullptr;
  QComboBox* mode_box_ = nullptr;
  bool export_pending_ = false;
  QString export_message_;
};

}  // namespace parallax::ui
