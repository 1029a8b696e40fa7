// parallax: the desktop application. `parallax path/to/project` opens that project.
#include <algorithm>
#include <cstdio>

#include <QApplication>
#include <QCommandLineParser>
#include <QSurfaceFormat>
#include <QVTKOpenGLNativeWidget.h>

#include "base/memory_tuning.h"
#include "base/openmp_wait.h"
#include "widgets/main_window.h"
#include "widgets/viewport.h"

int main(int argc, char** argv) {
  parallax::restartWithPassiveOpenMpWait();
  parallax::tuneMemoryAllocator(parallax::ProcessLife::Interactive);
  // VTK's widget needs its OpenGL format before the application exists.
  QSurfaceFormat::setDefaultFormat(QVTKOpenGLNativeWidget::defaultFormat());
  QApplication app(argc, argv);
  QApplication::setApplicationName("Parallax");
  QApplication::setApplicationVersion(PARALLAX_VERSION);
  QCommandLineParser parser;
  parser.setApplicationDescription("Parallax: photos to 3D models");
  parser.addHelpOption();
  parser.addVersionOption();
  parser.addPositionalArgument("project", "project folder to open");
  QCommandLineOption fps("measure-fps", "open the project, turn its dense cloud and its model once around in N frames each, "
                                        "print the frames per second and quit (tests/bench/gui_fps.sh)", "N");
  parser.addOption(fps);
  parser.process(app);
  parallax::ui::MainWindow window;
  window.show();
  if (!parser.positionalArguments().isEmpty()) window.openProject(parser.positionalArguments().first());
  if (parser.isSet(fps)) {
    const int frames = std::max(1, parser.value(fps).toInt());
    window.resize(1280, 800);
    QApplication::processEvents();
    for (const char* item : {"dense", "mesh", "texture"}) {
      window.showItem(item);
      QApplication::processEvents();
      const auto* mesh = window.viewport()->mesh();
      const double f = window.viewport()->measureFps(frames);
      const double turning = window.viewport()->measureFps(frames, true);
      std::printf("fps %s: %.1f still, %.1f while turning (%d frames, %zu points, %zu faces, viewport %dx%d)\n", item, f, turning, frames,
                  window.viewport()->scene().shownPoints(), mesh && window.viewport()->meshMode() != "points" ? mesh->mesh.faces.size() : size_t(0),
                  window.viewport()->width(), window.viewport()->height());
      std::fflush(stdout);
    }
    return 0;
  }
  return app.exec();
}
