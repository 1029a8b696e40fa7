#include "widgets/region_command.h"

#include <QObject>

namespace parallax::ui {

SetRegionCommand::SetRegionCommand(RegionState before, RegionState after, std::function<void(const RegionState&)> apply)
    : before_(std::move(before)), after_(std::move(after)), apply_(std::move(apply)) {
  setText(after_.roi == "off" ? QObject::tr("keep every point") : after_.roi == "auto" ? QObject::tr("automatic region")
                                                                                       : QObject::tr("region set by hand"));
}

}  // namespace parallax::ui
