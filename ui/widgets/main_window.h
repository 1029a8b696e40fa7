#pragma once
// The main window: project tree, 3D viewport and image browser, the selected stage's parameter
// panel, a log dock, and a status bar with progress and Cancel. Stages run off the UI thread.
#include <QMainWindow>
#include <memory>

#include "pipeline/pipeline.h"

class QLabel;
class QPlainTextEdit;
class QProgressBar;
class QPushButton;
class QTabWidget;
class QDoubleSpinBox;

namespace parallax::ui {

class ProjectTree;
class ParameterPanel;
class Viewport;
class ImageBrowser;
class StageRunner;

class MainWindow : public QMainWindow {
  Q_OBJECT
 public:
  explicit MainWindow(QWidget* parent = nullptr);
  ~MainWindow() override;

  // The same operations the menus and buttons perform (tests drive these directly).
  bool openProject(const QString& dir);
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

 signals:
  void runFinished(bool ok, bool cancelled);

 private:
  void buildMenus();
  void refresh();
  void showSparse();
  void explainUnregistered();
  void appendLog(const QString& line);
  void addRecent(const QString& dir);
  void updateRecentMenu();

  Pipeline pipeline_;
  std::unique_ptr<Project> project_;
  ProjectTree* tree_;
  ParameterPanel* params_;
  Viewport* viewport_;
  ImageBrowser* browser_;
  QTabWidget* tabs_;
  QPlainTextEdit* log_;
  QProgressBar* progress_;
  QLabel* status_;
  QPushButton* cancel_;
  QDoubleSpinBox* point_size_;
  StageRunner* runner_;
  class QMenu* recent_menu_ = nullptr;
  QString last_message_;
  std::string shown_model_;  // fingerprint of the sparse model in the viewport
};

}  // namespace parallax::ui
