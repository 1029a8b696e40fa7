# libparallax_core: the pipeline, one static library per folder. No Qt, no VTK.
#
# The layers: each folder names the folders it may use (and through them theirs). The libraries link
# that way, and a configure-time check (cmake/check_layers.cmake) refuses any #include of a folder
# not on the list. The check is what bites: every folder sits under the one include root core/, so
# a header-only include across the layers would otherwise compile, and a static library's
# unresolved call upward can still link when the executable pulls in everything.
set(PARALLAX_LAYERS
  base=
  geometry=
  camera=base
  project=base
  tasks=base
  scene=camera,geometry
  mesh=base,geometry,scene
  io=base,camera,mesh,scene
  features=io
  matching=base,camera,io
  sfm=base,geometry,io,scene
  mvs=base,geometry,io,scene,tasks
  stereo=base,io,mvs,scene
  texture=base,mesh,mvs
  eval=base,geometry,io,scene,stereo
  pipeline=base,eval,features,io,matching,mesh,mvs,project,scene,sfm,stereo,tasks,texture)
include(${PROJECT_SOURCE_DIR}/cmake/check_layers.cmake)
parallax_check_layers(${CMAKE_CURRENT_SOURCE_DIR} "${PARALLAX_LAYERS}")

# What every folder's library compiles with and links to (one set: the folders share the include
# root and the external libraries' headers appear across them).
add_library(parallax_core_common INTERFACE)
target_include_directories(parallax_core_common INTERFACE ${CMAKE_CURRENT_SOURCE_DIR} ${OpenCV_INCLUDE_DIRS})
target_compile_definitions(parallax_core_common INTERFACE PARALLAX_VERSION="${PROJECT_VERSION}")
target_link_libraries(parallax_core_common INTERFACE
  Eigen3::Eigen nlohmann_json::nlohmann_json opencv_core opencv_imgproc opencv_features2d opencv_calib3d opencv_flann
  Threads::Threads PNG::PNG JPEG::JPEG TIFF::TIFF Ceres::ceres PkgConfig::SQLITE3 PkgConfig::EXIV2 PkgConfig::XXHASH
  ${CMAKE_DL_LIBS} CGAL::CGAL ${OPENMESH_TOOLS} ${OPENMESH_CORE} assimp::assimp)

add_library(parallax_core INTERFACE)
foreach(entry IN LISTS PARALLAX_LAYERS)
  string(REGEX REPLACE "=.*" "" layer "${entry}")
  string(REGEX MATCH "=(.*)$" deps "${entry}")
  string(REPLACE "," ";" deps "${CMAKE_MATCH_1}")
  list(TRANSFORM deps PREPEND parallax_core_)
  file(GLOB_RECURSE sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${layer}/*.cpp)
  list(REMOVE_ITEM sources ${CMAKE_CURRENT_SOURCE_DIR}/mesh/open3d_module.cpp ${CMAKE_CURRENT_SOURCE_DIR}/stereo/wls_module.cpp)
  add_library(parallax_core_${layer} STATIC ${sources})
  target_compile_options(parallax_core_${layer} PRIVATE -Wall -Wextra -Wno-unused-parameter -Wno-missing-field-initializers)
  target_link_libraries(parallax_core_${layer} PUBLIC parallax_core_common ${deps})
  target_link_libraries(parallax_core INTERFACE parallax_core_${layer})
endforeach()
# Heavy templates stay in the few files that include them; CGAL wants its own warnings quiet.
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/mesh/hole_filling.cpp PROPERTIES COMPILE_OPTIONS "-Wno-unused-variable")

# libparallax_open3d.so: every call into Open3D, opened with dlopen when a mesh is made (see
# mesh/open3d_api.h), so that commands which make no mesh do not load Open3D's hundred libraries.
# It sits in lib/parallax of the build tree and of the installation, found from the executable's
# folder (../lib/parallax).
add_library(parallax_open3d MODULE mesh/open3d_module.cpp)
target_include_directories(parallax_open3d PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(parallax_open3d PRIVATE Open3D::Open3D Eigen3::Eigen)
set_target_properties(parallax_open3d PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib/parallax
  CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
add_dependencies(parallax_core_mesh parallax_open3d)
install(TARGETS parallax_open3d LIBRARY DESTINATION lib/parallax)

# libparallax_wls.so: OpenCV's ximgproc (the stereo rig's disparity filter), opened when that filter
# is asked for (stereo/wls_api.h). The core links neither ximgproc nor imgcodecs, which bring GDAL
# and about 120 libraries (core/io/image_codec.h reads and writes the pictures itself).
add_library(parallax_wls MODULE stereo/wls_module.cpp)
target_include_directories(parallax_wls PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${OpenCV_INCLUDE_DIRS})
target_link_libraries(parallax_wls PRIVATE opencv_ximgproc opencv_calib3d opencv_core)
set_target_properties(parallax_wls PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib/parallax
  CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
add_dependencies(parallax_core_stereo parallax_wls)
install(TARGETS parallax_wls LIBRARY DESTINATION lib/parallax)
