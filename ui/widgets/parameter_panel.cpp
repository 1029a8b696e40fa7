#include "widgets/parameter_panel.h"

#include <QCheckBox>
#include <QComboBox>
#include <QDoubleSpinBox>
#include <QFormLayout>
#include <QLabel>
#include <QLineEdit>
#include <QPushButton>
#include <QSpinBox>
#include <QToolButton>
#include <QVBoxLayout>
#include <cmath>

#include "base/error.h"

namespace parallax::ui {

ParameterPanel::ParameterPanel(const Pipeline& pipeline, QWidget* parent) : QWidget(parent), pipeline_(pipeline) {
  auto* layout = new QVBoxLayout(this);
  title_ = new QLabel(tr("Select a stage in the project tree"), this);
  title_->setWordWrap(true);
  QFont f = title_->font();
  f.setBold(true);
  title_->setFont(f);
  layout->addWidget(title_);
  auto* presetRow = new QHBoxLayout;
  presetRow->addWidget(new QLabel(tr("Preset:"), this));
  preset_ = new QComboBox(this);
  preset_->addItems({"fast", "balanced", "high"});
  preset_->setToolTip(tr("Fast / Balanced / High quality, for every stage of the project"));
  presetRow->addWidget(preset_, 1);
  layout->addLayout(presetRow);
  form_ = new QFormLayout;
  layout->addLayout(form_);
  // Parameters most people never need, folded away.
  more_ = new QToolButton(this);
  more_->setObjectName("moreParameters");
  more_->setText(tr("More"));
  more_->setCheckable(true);
  more_->setToolButtonStyle(Qt::ToolButtonTextBesideIcon);
  more_->setArrowType(Qt::RightArrow);
  more_->setAutoRaise(true);
  layout->addWidget(more_);
  more_box_ = new QWidget(this);
  more_form_ = new QFormLayout(more_box_);
  more_form_->setContentsMargins(0, 0, 0, 0);
  more_box_->setVisible(false);
  layout->addWidget(more_box_);
  connect(more_, &QToolButton::toggled, this, &ParameterPanel::setMoreShown);
  error_ = new QLabel(this);
  error_->setStyleSheet("color: #d04040;");
  error_->setWordWrap(true);
  layout->addWidget(error_);
  auto* reset = new QPushButton(tr("Reset to defaults"), this);
  reset->setObjectName("resetDefaults");
  layout->addWidget(reset);
  layout->addStretch(1);
  connect(preset_, &QComboBox::currentTextChanged, this, [this](const QString& p) {
    if (building_ || !project_) return;
    project_->preset = p.toStdString();
    project_->save();
    rebuild();
    emit parametersChanged(QString::fromStdString(stage_));
  });
  connect(reset, &QPushButton::clicked, this, [this] {
    if (!project_ || stage_.empty()) return;
    project_->stage(stage_).params = nlohmann::json::object();
    project_->save();
    rebuild();
    emit parametersChanged(QString::fromStdString(stage_));
  });
}

void ParameterPanel::showStage(Project* project, const std::string& stage) {
  project_ = project;
  stage_ = pipeline_.find(stage) ? stage : "";
  rebuild();
}

QWidget* ParameterPanel::editorFor(const std::string& param) const {
  auto it = editors_.find(param);
  return it == editors_.end() ? nullptr : it->second;
}

QString ParameterPanel::labelFor(const std::string& param) const {
  auto it = labels_.find(param);
  return it == labels_.end() ? QString() : it->second;
}

bool ParameterPanel::isFolded(const std::string& param) const {
  const QWidget* e = editorFor(param);
  return e && e->parentWidget() == more_box_;
}

void ParameterPanel::setMoreShown(bool on) {
  if (more_->isChecked() != on) more_->setChecked(on);
  more_->setArrowType(on ? Qt::DownArrow : Qt::RightArrow);
  more_box_->setVisible(on);
}

QString ParameterPanel::apply(const ParamSpec& spec, const nlohmann::json& value) {
  const std::string why = spec.validate(value);
  if (!why.empty()) {
    const QString msg = QString::fromStdString(spec.name + ": " + why);
    error_->setText(msg);
    return msg;
  }
  error_->clear();
  if (!project_) return {};
  const nlohmann::json def = spec.presetValue(presetFromName(project_->preset));
  auto& params = project_->stage(stage_).params;
  if (value == def) params.erase(spec.name);
  else params[spec.name] = value;
  project_->save();
  emit parametersChanged(QString::fromStdString(stage_));
  return {};
}

QString ParameterPanel::setValueText(const std::string& param, const QString& text) {
  const Stage* s = pipeline_.find(stage_);
  const ParamSpec* spec = s ? s->schema().find(param) : nullptr;
  if (!spec) return tr("unknown parameter");
  nlohmann::json v;
  try {
    v = spec->parse(text.toStdString());
  } catch (const Error& e) {
    error_->setText(QString::fromStdString(e.what()));
    return QString::fromStdString(e.what());
  }
  const QString r = apply(*spec, v);
  if (r.isEmpty()) rebuild();
  return r;
}

void ParameterPanel::rebuild() {
  building_ = true;
  while (form_->rowCount() > 0) form_->removeRow(0);
  while (more_form_->rowCount() > 0) more_form_->removeRow(0);
  editors_.clear();
  labels_.clear();
  error_->clear();
  const Stage* s = pipeline_.find(stage_);
  if (!project_ || !s) {
    title_->setText(tr("Select a stage in the project tree"));
    building_ = false;
    return;
  }
  preset_->setCurrentText(QString::fromStdString(project_->preset));
  title_->setText(QString::fromStdString(s->schema().title) + tr(" — parameters"));
  nlohmann::json values;
  try {
    values = pipeline_.resolveParams(*project_, stage_);
  } catch (const Error& e) {
    error_->setText(QString::fromStdString(e.what()));
    values = s->schema().resolve(presetFromName(project_->preset), {});
  }
  for (const auto& spec : s->schema().params) {
    QWidget* editor = nullptr;
    const nlohmann::json v = values[spec.name];
    const QString tip = QString::fromStdString(spec.helpSentence() + (spec.unit.empty() ? "" : " (" + spec.unit + ")") +
                                               ".\nDefault: " + valueToText(spec.def) + ". In project.json and the command line: " +
                                               s->schema().stage + "." + spec.name);
    QWidget* parent = spec.level == ParamLevel::More ? more_box_ : static_cast<QWidget*>(this);
    const ParamSpec* sp = &spec;
    switch (spec.type) {
      case ParamType::Int: {
        auto* box = new QSpinBox(parent);
        box->setRange(static_cast<int>(std::max(-1e9, spec.min)), static_cast<int>(std::min(1e9, spec.max)));
        box->setValue(v.get<int>());
        if (!spec.unit.empty()) box->setSuffix(" " + QString::fromStdString(spec.unit));
        connect(box, &QSpinBox::editingFinished, this, [this, box, sp] { if (!building_) apply(*sp, box->value()); });
        editor = box;
        break;
      }
      case ParamType::Float: {
        auto* box = new QDoubleSpinBox(parent);
        box->setDecimals(4);
        box->setRange(std::max(-1e9, spec.min), std::min(1e9, spec.max));
        box->setSingleStep(std::abs(v.get<double>()) > 1 ? 0.5 : 0.01);
        box->setValue(v.get<double>());
        if (!spec.unit.empty()) box->setSuffix(" " + QString::fromStdString(spec.unit));
        connect(box, &QDoubleSpinBox::editingFinished, this, [this, box, sp] { if (!building_) apply(*sp, box->value()); });
        editor = box;
        break;
      }
      case ParamType::Bool: {
        auto* box = new QCheckBox(parent);
        box->setChecked(v.get<bool>());
        connect(box, &QCheckBox::toggled, this, [this, sp](bool on) { if (!building_) apply(*sp, on); });
        editor = box;
        break;
      }
      case ParamType::Choice: {
        auto* box = new QComboBox(parent);
        for (const auto& c : spec.choices) box->addItem(QString::fromStdString(c));
        box->setCurrentText(QString::fromStdString(v.get<std::string>()));
        connect(box, &QComboBox::currentTextChanged, this, [this, sp](const QString& t) { if (!building_) apply(*sp, t.toStdString()); });
        editor = box;
        break;
      }
    }
    editor->setToolTip(tip);
    editor->setObjectName(QString::fromStdString("param_" + spec.name));
    const QString text = QString::fromStdString(spec.label.empty() ? spec.name : spec.label);
    auto* label = new QLabel(text, parent);
    label->setToolTip(tip);
    label->setWordWrap(true);
    (spec.level == ParamLevel::More ? more_form_ : form_)->addRow(label, editor);
    editors_[spec.name] = editor;
    labels_[spec.name] = text;
  }
  more_->setVisible(more_form_->rowCount() > 0);
  building_ = false;
}

}  // namespace parallax::ui
