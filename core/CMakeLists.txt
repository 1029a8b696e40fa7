# libparallax_core: the pipeline. No Qt, no VTK.
file(GLOB_RECURSE CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(REMOVE_ITEM CORE_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/mesh/open3d_module.cpp ${CMAKE_CURRENT_SOURCE_DIR}/stereo/wls_module.cpp)
add_library(parallax_core STATIC ${CORE_SOURCES})
target_include_directories(parallax_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(parallax_core PRIVATE -Wall -Wextra -Wno-unused-parameter -Wno-missing-field-initializers)
target_compile_definitions(parallax_core PUBLIC PARALLAX_VERSION="${PROJECT_VERSION}")
target_link_libraries(parallax_core
  PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json opencv_core opencv_imgproc opencv_features2d opencv_calib3d opencv_flann
         Threads::Threads
  PRIVATE PNG::PNG JPEG::JPEG TIFF::TIFF Ceres::ceres PkgConfig::SQLITE3 PkgConfig::EXIV2 PkgConfig::XXHASH
          ${CMAKE_DL_LIBS} CGAL::CGAL ${OPENMESH_TOOLS} ${OPENMESH_CORE} assimp::assimp)
# Heavy templates stay in the few files that include them; CGAL wants its own warnings quiet.
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/mesh/hole_filling.cpp PROPERTIES COMPILE_OPTIONS "-Wno-unused-variable")
target_include_directories(parallax_core PUBLIC ${OpenCV_INCLUDE_DIRS})

# libparallax_open3d.so: every call into Open3D, opened with dlopen when a mesh is made (see
# mesh/open3d_api.h), so that commands which make no mesh do not load Open3D's hundred libraries.
# It sits in lib/parallax of the build tree and of the installation, found from the executable's
# folder (../lib/parallax).
add_library(parallax_open3d MODULE mesh/open3d_module.cpp)
target_include_directories(parallax_open3d PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(parallax_open3d PRIVATE Open3D::Open3D Eigen3::Eigen)
set_target_properties(parallax_open3d PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib/parallax
  CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
add_dependencies(parallax_core parallax_open3d)
install(TARGETS parallax_open3d LIBRARY DESTINATION lib/parallax)

# libparallax_wls.so: OpenCV's ximgproc (the stereo rig's disparity filter), opened when that filter
# is asked for (stereo/wls_api.h). The core links neither ximgproc nor imgcodecs, which bring GDAL
# and about 120 libraries (core/io/image_codec.h reads and writes the pictures itself).
add_library(parallax_wls MODULE stereo/wls_module.cpp)
target_include_directories(parallax_wls PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${OpenCV_INCLUDE_DIRS})
target_link_libraries(parallax_wls PRIVATE opencv_ximgproc opencv_calib3d opencv_core)
set_target_properties(parallax_wls PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib/parallax
  CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
add_dependencies(parallax_core parallax_wls)
install(TARGETS parallax_wls LIBRARY DESTINATION lib/parallax)
