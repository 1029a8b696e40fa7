// parallax: the desktop application. `parallax path/to/project` opens that project.
#include <QApplication>
#include <QCommandLineParser>
#include <QSurfaceFormat>
#include <QVTKOpenGLNativeWidget.h>

#include "widgets/main_window.h"

int main(int argc, char** argv) {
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
  parser.process(app);
  parallax::ui::MainWindow window;
  window.show();
  if (!parser.positionalArguments().isEmpty()) window.openProject(parser.positionalArguments().first());
  return app.exec();
}
