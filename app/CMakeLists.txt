# parallax-cli: batch pipeline + offscreen rendering. It links OSMesa directly (see render_command.cpp);
# the GUI executable must not, because it renders through GLX.
find_package(OSMesa QUIET)
find_library(OSMESA_LIBRARY OSMesa REQUIRED)
add_executable(parallax-cli cli/main.cpp cli/progress_printer.cpp cli/stage_flags.cpp cli/commands.cpp cli/render_command.cpp cli/surface_commands.cpp cli/check_command.cpp)
target_compile_options(parallax-cli PRIVATE -Wall -Wextra -Wno-unused-parameter)
target_link_libraries(parallax-cli PRIVATE parallax_core parallax_scene CLI11::CLI11 ${OSMESA_LIBRARY})
vtk_module_autoinit(TARGETS parallax-cli MODULES VTK::RenderingOpenGL2 VTK::InteractionStyle)
install(TARGETS parallax-cli RUNTIME DESTINATION bin)

if(TARGET parallax_ui)
  add_executable(parallax gui/main.cpp)
  target_compile_options(parallax PRIVATE -Wall -Wno-unused-parameter)
  target_link_libraries(parallax PRIVATE parallax_ui)
  vtk_module_autoinit(TARGETS parallax MODULES VTK::RenderingOpenGL2 VTK::InteractionStyle VTK::GUISupportQt)
  install(TARGETS parallax RUNTIME DESTINATION bin)
endif()
