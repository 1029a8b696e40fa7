#include "widgets/holes_panel.h"

#include <QDoubleSpinBox>
#include <QHBoxLayout>
#include <QHeaderView>
#include <QLabel>
#include <QPushButton>
#include <QTableWidget>
#include <QToolButton>
#include <QVBoxLayout>

namespace parallax::ui {

namespace {

// A cell that sorts by its number, not by its text.
class NumberItem : public QTableWidgetItem {
 public:
  NumberItem(double value, const QString& text) : QTableWidgetItem(text) {
    setData(Qt::UserRole, value);
    setTextAlignment(Qt::AlignRight | Qt::AlignVCenter);
  }
  bool operator<(const QTableWidgetItem& other) const override {
    return data(Qt::UserRole).toDouble() < other.data(Qt::UserRole).toDouble();
  }
};

QString size3(double v) { return QString::number(v, 'g', 3); }

}  // namespace

HolesPanel::HolesPanel(QWidget* parent) : QWidget(parent) {
  auto* layout = new QVBoxLayout(this);
  summary_ = new QLabel(tr("No hole list yet: run the Holes stage"), this);
  summary_->setWordWrap(true);
  layout->addWidget(summary_);
  table_ = new QTableWidget(0, 5, this);
  table_->setObjectName("holesTable");
  table_->setHorizontalHeaderLabels({tr("Hole"), tr("Rim edges"), tr("Rim length"), tr("Area"), tr("Status")});
  table_->horizontalHeaderItem(2)->setToolTip(tr("Length of the hole's rim, in the model's units"));
  table_->horizontalHeaderItem(3)->setToolTip(tr("Estimated area of the missing surface, in the model's units squared"));
  table_->setSelectionBehavior(QAbstractItemView::SelectRows);
  table_->setSelectionMode(QAbstractItemView::ExtendedSelection);
  table_->setEditTriggers(QAbstractItemView::NoEditTriggers);
  table_->verticalHeader()->setVisible(false);
  table_->horizontalHeader()->setStretchLastSection(true);
  table_->setSortingEnabled(true);
  table_->setMouseTracking(true);
  layout->addWidget(table_, 1);

  fill_ = new QPushButton(tr("Fill selected"), this);
  fill_->setObjectName("fillSelected");
  fill_->setToolTip(tr("Close the selected holes with a patch that continues the surface (undo: Ctrl+Z)"));
  layout->addWidget(fill_);
  auto* row = new QHBoxLayout;
  fill_below_ = new QPushButton(tr("Fill all smaller than"), this);
  fill_below_->setObjectName("fillBelow");
  fill_below_->setToolTip(tr("Close every open hole whose rim is shorter than this share of the model's size"));
  below_ = new QDoubleSpinBox(this);
  below_->setRange(0.1, 100);
  below_->setValue(10);
  below_->setSuffix(tr(" % of the model"));
  below_->setToolTip(fill_below_->toolTip());
  row->addWidget(fill_below_);
  row->addWidget(below_, 1);
  layout->addLayout(row);
  auto* undoRow = new QHBoxLayout;
  undo_ = new QToolButton(this);
  redo_ = new QToolButton(this);
  undoRow->addWidget(undo_);
  undoRow->addWidget(redo_);
  undoRow->addStretch(1);
  layout->addLayout(undoRow);

  connect(table_, &QTableWidget::cellEntered, this, [this](int r, int) { emit holeHovered(idOfRow(r)); });
  connect(table_, &QTableWidget::currentCellChanged, this, [this](int r, int, int, int) {
    if (!filling_ && r >= 0) emit holeSelected(idOfRow(r));
  });
  connect(fill_, &QPushButton::clicked, this, [this] {
    QList<int> ids;
    for (const auto& range : table_->selectedRanges())
      for (int r = range.topRow(); r <= range.bottomRow(); ++r) {
        const HoleInfo* h = list_.find(idOfRow(r));
        if (h && h->open()) ids << h->id;
      }
    if (!ids.isEmpty()) emit fillRequested(ids);
  });
  connect(fill_below_, &QPushButton::clicked, this, [this] {
    const QList<int> ids = holesBelow(below_->value() / 100.0);
    if (!ids.isEmpty()) emit fillRequested(ids);
  });
}

void HolesPanel::setUndoActions(QAction* undo, QAction* redo) {
  undo_->setDefaultAction(undo);
  redo_->setDefaultAction(redo);
}

void HolesPanel::setBusy(bool busy) {
  fill_->setEnabled(!busy);
  fill_below_->setEnabled(!busy);
}

int HolesPanel::idOfRow(int row) const {
  const QTableWidgetItem* it = row >= 0 ? table_->item(row, 0) : nullptr;
  return it ? it->data(Qt::UserRole).toInt() : -1;
}

int HolesPanel::rows() const { return table_->rowCount(); }

int HolesPanel::selectedHole() const { return idOfRow(table_->currentRow()); }

QList<int> HolesPanel::holesBelow(double share) const {
  QList<int> ids;
  for (const auto& h : list_.holes)
    if (h.open() && h.perimeter < share * list_.model_size) ids << h.id;
  return ids;
}

void HolesPanel::selectHole(int id) {
  for (int r = 0; r < table_->rowCount(); ++r)
    if (idOfRow(r) == id) {
      table_->setCurrentCell(r, 0);
      table_->selectRow(r);
      table_->scrollToItem(table_->item(r, 0));
      return;
    }
}

void HolesPanel::setHoles(const HoleList& list) {
  const int keep = selectedHole();
  list_ = list;
  filling_ = true;
  table_->setSortingEnabled(false);
  table_->setRowCount(int(list.holes.size()));
  int r = 0;
  for (const auto& h : list.holes) {
    table_->setItem(r, 0, new NumberItem(h.id, QString::number(h.id)));
    table_->setItem(r, 1, new NumberItem(double(h.edges), QString::number(h.edges)));
    table_->setItem(r, 2, new NumberItem(h.perimeter, size3(h.perimeter)));
    table_->setItem(r, 3, new NumberItem(h.area, size3(h.area)));
    auto* status = new QTableWidgetItem(QString::fromStdString(h.status));
    if (!h.reason.empty()) status->setToolTip(QString::fromStdString(h.reason));
    table_->setItem(r, 4, status);
    ++r;
  }
  table_->setSortingEnabled(true);
  table_->resizeColumnsToContents();
  filling_ = false;
  const size_t filled = list.holes.size() - list.open;
  summary_->setText(list.holes.empty() && list.model_size == 0
                        ? tr("No hole list yet: run the Holes stage")
                        : tr("%1 hole(s): %2 filled, %3 open. %4")
                              .arg(list.holes.size())
                              .arg(filled)
                              .arg(list.open)
                              .arg(list.watertight ? tr("The mesh is watertight.") : tr("Click near a rim in the 3D view to pick a hole.")));
  if (keep >= 0) {
    filling_ = true;
    selectHole(keep);
    filling_ = false;
  }
}

}  // namespace parallax::ui
