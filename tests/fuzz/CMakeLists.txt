# libFuzzer harnesses for every loader of files a user or another program made, and a TSan build
# of the thread pool and cancellation. A project of its own, built with clang by tests/fuzz/run.sh
# (the loaders' sources only: minutes, not the whole pipeline).
cmake_minimum_required(VERSION 3.20)
project(parallax_fuzz C CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "the fuzz harnesses need clang (CXX=clang++)")
endif()
find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()
get_filename_component(CORE ${CMAKE_CURRENT_SOURCE_DIR}/../../core ABSOLUTE)
find_package(Threads REQUIRED)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc)
find_package(PNG REQUIRED)
find_package(JPEG REQUIRED)
find_package(TIFF REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(nlohmann_json REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(SQLITE3 REQUIRED IMPORTED_TARGET sqlite3)
pkg_check_modules(EXIV2 REQUIRED IMPORTED_TARGET exiv2)
pkg_check_modules(XXHASH REQUIRED IMPORTED_TARGET libxxhash)

set(SAN -fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer -g -O1)
add_library(loaders STATIC
  ${CORE}/base/atomic_file.cpp ${CORE}/base/log.cpp ${CORE}/camera/camera.cpp
  ${CORE}/scene/point_cloud.cpp ${CORE}/scene/reconstruction.cpp ${CORE}/mesh/triangle_mesh.cpp
  ${CORE}/io/model_io.cpp ${CORE}/io/ply_cloud.cpp ${CORE}/io/ply_mesh.cpp ${CORE}/io/known_cameras.cpp
  ${CORE}/io/database.cpp ${CORE}/io/image_metadata.cpp ${CORE}/io/image_codec.cpp ${CORE}/io/sensor_table.cpp ${CORE}/project/project.cpp
  ${CORE}/io/kitti_calib.cpp)
target_include_directories(loaders PUBLIC ${CORE} ${OpenCV_INCLUDE_DIRS})
target_compile_definitions(loaders PUBLIC PARALLAX_VERSION="fuzz")
target_compile_options(loaders PUBLIC ${SAN} -fsanitize=fuzzer-no-link)
target_link_options(loaders PUBLIC ${SAN})
target_link_libraries(loaders PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json ${OpenCV_LIBS} Threads::Threads
  PkgConfig::SQLITE3 PkgConfig::EXIV2 PkgConfig::XXHASH PNG::PNG JPEG::JPEG TIFF::TIFF)

set(HARNESSES fuzz_project_json fuzz_colmap_text fuzz_ply fuzz_known_cameras fuzz_database fuzz_image)
foreach(h ${HARNESSES})
  add_executable(${h} ${h}.cpp)
  target_link_libraries(${h} PRIVATE loaders)
  target_link_options(${h} PRIVATE -fsanitize=fuzzer)
endforeach()

# ThreadSanitizer: the thread pool, progress reporting and cancellation under contention.
set(TSAN -fsanitize=thread -fno-omit-frame-pointer -g -O1)
add_executable(tsan_threads tsan_threads.cpp ${CORE}/base/thread_pool.cpp ${CORE}/base/progress.cpp ${CORE}/base/log.cpp)
target_include_directories(tsan_threads PRIVATE ${CORE})
target_compile_options(tsan_threads PRIVATE ${TSAN})
target_link_options(tsan_threads PRIVATE ${TSAN})
target_link_libraries(tsan_threads PRIVATE Threads::Threads)
