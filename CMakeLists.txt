cmake_minimum_required(VERSION 3.20)
# C is enabled because Debian's VTK config calls find_package(MPI COMPONENTS C).
project(parallax VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
  set(CMAKE_C_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

option(PARALLAX_NATIVE "Tune for the build machine's CPU (-march=native); packaging turns it off" ON)
option(PARALLAX_BUILD_TESTS "Build the tests" ON)
option(PARALLAX_BUILD_GUI "Build the Qt/VTK desktop application" ON)

# One set of code-generation flags for every target: Eigen's fixed-size types change layout with the
# instruction set (alignment), so mixing -march=native and generic objects breaks the ABI.
add_compile_options($<$<CONFIG:Release>:-O3>)
if(PARALLAX_NATIVE)
  add_compile_options(-march=native)
endif()

find_package(Threads REQUIRED)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs features2d calib3d flann ximgproc)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Ceres REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(CLI11 REQUIRED)
find_package(PkgConfig REQUIRED)
# Photos are read and written with these directly (core/io/image_codec.h), not through OpenCV.
find_package(PNG REQUIRED)
find_package(JPEG REQUIRED)
find_package(TIFF REQUIRED)
# Surface: Open3D (screened Poisson), CGAL (hole filling), OpenMesh (decimation), assimp (export).
find_package(Open3D REQUIRED)
find_package(CGAL REQUIRED)
# Debian's OpenMeshConfig.cmake names an include folder that does not exist: find the libraries directly.
find_library(OPENMESH_CORE OpenMeshCore REQUIRED)
find_library(OPENMESH_TOOLS OpenMeshTools REQUIRED)
find_package(assimp REQUIRED)
pkg_check_modules(SQLITE3 REQUIRED IMPORTED_TARGET sqlite3)
pkg_check_modules(EXIV2 REQUIRED IMPORTED_TARGET exiv2)
pkg_check_modules(XXHASH REQUIRED IMPORTED_TARGET libxxhash)
# VTK for the viewport and offscreen rendering; found here so vtk_module_autoinit is visible everywhere.
find_package(VTK REQUIRED COMPONENTS CommonCore CommonDataModel RenderingCore RenderingOpenGL2 IOImage
  InteractionStyle InteractionWidgets OPTIONAL_COMPONENTS GUISupportQt)
if(PARALLAX_BUILD_GUI)
  find_package(Qt5 COMPONENTS Widgets Concurrent Test)
endif()

add_subdirectory(core)
add_subdirectory(ui)   # always: the offscreen renderer needs its scene code; the GUI part is optional
add_subdirectory(app)

if(PARALLAX_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

# Desktop integration and the Debian package (cpack -G DEB in a build configured with
# -DPARALLAX_NATIVE=OFF, so the binaries run on any x86-64 machine).
install(FILES resources/parallax.desktop DESTINATION share/applications)
install(FILES resources/icons/parallax.svg DESTINATION share/icons/hicolor/scalable/apps)
set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME parallax)
set(CPACK_PACKAGE_VENDOR "Parallax")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "Turns a folder of photos into a 3D model (structure from motion, CPU only)")
set(CPACK_PACKAGE_CONTACT "Parallax developers <parallax@localhost>")
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION graphics)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)  # runtime dependencies from the linked libraries
include(CPack)
