# libparallax_core: the pipeline. No Qt, no VTK.
file(GLOB_RECURSE CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(parallax_core STATIC ${CORE_SOURCES})
target_include_directories(parallax_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(parallax_core PRIVATE -Wall -Wextra -Wno-unused-parameter -Wno-missing-field-initializers)
target_compile_definitions(parallax_core PUBLIC PARALLAX_VERSION="${PROJECT_VERSION}")
target_link_libraries(parallax_core
  PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json ${OpenCV_LIBS} Threads::Threads
  PRIVATE Ceres::ceres PkgConfig::SQLITE3 PkgConfig::EXIV2 PkgConfig::XXHASH
          Open3D::Open3D CGAL::CGAL ${OPENMESH_TOOLS} ${OPENMESH_CORE} assimp::assimp)
# Heavy templates stay in the few files that include them; CGAL wants its own warnings quiet.
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/mesh/hole_filling.cpp PROPERTIES COMPILE_OPTIONS "-Wno-unused-variable")
target_include_directories(parallax_core PUBLIC ${OpenCV_INCLUDE_DIRS})
