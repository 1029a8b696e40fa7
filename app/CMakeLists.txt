# parallax-cli: the batch pipeline. Its offscreen renderer (VTK through OSMesa) is a program of
# its own, lib/parallax/parallax-render, which `parallax-cli render` executes in its place: linking
# VTK and OSMesa into parallax-cli cost every command 0.13 s at start. Only parallax-render links
# OSMesa (see render_main.cpp); the GUI executable must not, because it renders through GLX.
find_package(OSMesa QUIET)
find_library(OSMESA_LIBRARY OSMesa REQUIRED)
add_executable(parallax-cli cli/main.cpp cli/progress_printer.cpp cli/stage_flags.cpp cli/commands.cpp cli/render_command.cpp cli/surface_commands.cpp cli/check_command.cpp cli/roi_command.cpp)
target_compile_options(parallax-cli PRIVATE -Wall -Wextra -Wno-unused-parameter)
target_link_libraries(parallax-cli PRIVATE parallax_core CLI11::CLI11)
install(TARGETS parallax-cli RUNTIME DESTINATION bin)

add_executable(parallax-render cli/render_main.cpp)
target_compile_options(parallax-render PRIVATE -Wall -Wextra -Wno-unused-parameter)
target_link_libraries(parallax-render PRIVATE parallax_scene ${OSMESA_LIBRARY})
set_target_properties(parallax-render PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib/parallax)
vtk_module_autoinit(TARGETS parallax-render MODULES VTK::RenderingOpenGL2 VTK::InteractionStyle)
add_dependencies(parallax-cli parallax-render)
install(TARGETS parallax-render RUNTIME DESTINATION lib/parallax)

if(TARGET parallax_ui)
  add_executable(parallax gui/main.cpp)
  target_compile_options(parallax PRIVATE -Wall -Wno-unused-parameter)
  target_link_libraries(parallax PRIVATE parallax_ui)
  vtk_module_autoinit(TARGETS parallax MODULES VTK::RenderingOpenGL2 VTK::InteractionStyle VTK::GUISupportQt)
  install(TARGETS parallax RUNTIME DESTINATION bin)
endif()
