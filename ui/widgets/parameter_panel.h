#pragma once
// The parameter panel of one stage, generated from the stage's schema: a typed editor per
// parameter with its help as tooltip, presets, reset to default. Values that do not validate are
// refused with the reason; accepted values are written into the project (and so project.json).
#include <QWidget>
#include <functional>
#include <map>

#include "pipeline/pipeline.h"

class QFormLayout;
class QLabel;
class QComboBox;
class QToolButton;

namespace parallax::ui {

class ParameterPanel : public QWidget {
  Q_OBJECT
 public:
  ParameterPanel(const Pipeline& pipeline, QWidget* parent = nullptr);
  // Shows the stage's parameters with the project's current values.
  void showStage(Project* project, const std::string& stage);
  // Shows where the work runs (pipeline/executor.h): this computer, or a Slurm cluster with its
  // settings (partition, cores, memory, time per job...), saved in project.json's "executor".
  void showExecutor(Project* project);
  bool showingExecutor() const { return executor_; }
  // Picks "local" or "slurm" as if chosen in the list; returns the refusal reason ("" when accepted).
  QString setExecutorType(const std::string& type);
  QString executorNote() const;
  const std::string& stage() const { return stage_; }
  // Sets a parameter as if typed by the user; returns the refusal reason ("" when accepted).
  QString setValueText(const std::string& param, const QString& text);
  QWidget* editorFor(const std::string& param) const;
  // The label shown beside a parameter's editor, and whether it is folded under "More".
  QString labelFor(const std::string& param) const;
  bool isFolded(const std::string& param) const;
  void setMoreShown(bool on);

 signals:
  void parametersChanged(QString stage);  // the project was edited and saved

 private:
  void rebuild();
  void addExecutorChoice();
  void updateExecutorRows();  // the cluster's rows editable only when it is chosen, and the note
  const StageSchema* schema() const;  // the stage's, or the executor's settings
  QString apply(const ParamSpec& spec, const nlohmann::json& value);
  const Pipeline& pipeline_;
  Project* project_ = nullptr;
  std::string stage_;
  QFormLayout* form_ = nullptr;
  QFormLayout* more_form_ = nullptr;
  QWidget* more_box_ = nullptr;
  QToolButton* more_ = nullptr;
  std::map<std::string, QString> labels_;
  QLabel* title_ = nullptr;
  QLabel* error_ = nullptr;
  QComboBox* preset_ = nullptr;
  std::map<std::string, QWidget*> editors_;
  bool building_ = false;
  bool executor_ = false;
  QWidget* preset_row_ = nullptr;
  QLabel* note_ = nullptr;
};

}  // namespace parallax::ui
