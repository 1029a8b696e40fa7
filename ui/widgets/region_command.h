#pragma once
// A change of the region of interest as an undoable command. What it changes is data in the
// project (dense.roi, and the box set by hand in PROJECT/roi.json); `apply` writes a state, so
// redo and undo are the two states written in turn.
#include <QUndoCommand>
#include <functional>
#include <string>

namespace parallax::ui {

struct RegionState {
  std::string roi = "off";  // dense.roi: off, auto, or the box file
  std::string box;          // the box file's text when roi names PROJECT/roi.json (empty: leave the file)
  bool operator==(const RegionState& o) const { return roi == o.roi && box == o.box; }
};

class SetRegionCommand : public QUndoCommand {
 public:
  SetRegionCommand(RegionState before, RegionState after, std::function<void(const RegionState&)> apply);
  void redo() override { apply_(after_); }
  void undo() override { apply_(before_); }

 private:
  RegionState before_, after_;
  std::function<void(const RegionState&)> apply_;
};

}  // namespace parallax::ui
