find_package(GTest REQUIRED)

# Shared helpers: dataset location, temp folders, running the pipeline.
add_library(parallax_testlib STATIC support/test_support.cpp)
target_include_directories(parallax_testlib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
# Tests read and write pictures with OpenCV too: an independent check of core/io/image_codec.
target_link_libraries(parallax_testlib PUBLIC parallax_core ${OpenCV_LIBS} GTest::gtest PRIVATE PkgConfig::SQLITE3)
target_compile_definitions(parallax_testlib PUBLIC
  PARALLAX_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  PARALLAX_CLI="$<TARGET_FILE:parallax-cli>")

# Photos darkened or grained for the exposure bench (tests/bench/exposure.sh).
add_executable(spoil_photos bench/spoil_photos.cpp)
target_link_libraries(spoil_photos PRIVATE parallax_testlib)

# parallax_test(NAME sources... [FILTER gtest-filter]): FILTER picks what ctest runs of it.
function(parallax_test name)
  cmake_parse_arguments(PT "" "FILTER" "" ${ARGN})
  add_executable(${name} ${PT_UNPARSED_ARGUMENTS})
  target_link_libraries(${name} PRIVATE parallax_testlib GTest::gtest_main)
  if(PT_FILTER)
    add_test(NAME ${name} COMMAND ${name} --gtest_filter=${PT_FILTER})
  else()
    add_test(NAME ${name} COMMAND ${name})
  endif()
endfunction()

parallax_test(unit_tests
  unit/test_camera.cpp unit/test_geometry.cpp unit/test_bundle_adjustment.cpp unit/test_params.cpp
  unit/tasks/test_reuse_key.cpp unit/mesh/test_holes.cpp unit/texture/test_texturing.cpp unit/executor/test_executor.cpp unit/test_option_checks.cpp unit/test_database.cpp unit/test_matching.cpp unit/test_project.cpp unit/test_model_io.cpp unit/test_features.cpp unit/test_pose_eval.cpp unit/test_image_metadata.cpp unit/test_image_codec.cpp unit/test_mvs.cpp unit/test_stereo.cpp unit/test_retrieval.cpp unit/test_motion_averaging.cpp unit/test_next_best_view.cpp unit/test_memory_tuning.cpp unit/geometry/test_upright.cpp unit/mvs/test_view_mask.cpp)
target_link_libraries(unit_tests PRIVATE PkgConfig::EXIV2)
parallax_test(sample_sfm_test integration/test_sample_sfm.cpp)
parallax_test(bad_input_test integration/test_bad_input.cpp)
parallax_test(cli_test integration/test_cli.cpp)
add_dependencies(cli_test parallax-cli)
add_dependencies(bad_input_test parallax-cli)
parallax_test(dataset_sparse_test integration/test_datasets_sparse.cpp)
set_tests_properties(dataset_sparse_test PROPERTIES TIMEOUT 1800)
set_tests_properties(sample_sfm_test cli_test PROPERTIES TIMEOUT 600)
parallax_test(sparse_scale_test integration/test_sparse_scale.cpp)
set_tests_properties(sparse_scale_test PROPERTIES TIMEOUT 900)

# GUI tests run under Xvfb (Mesa software GL), as a user's desktop would.
if(TARGET parallax_ui AND TARGET Qt5::Test)
  set(CMAKE_AUTOMOC ON)
  add_executable(gui_test gui/test_main_window.cpp)
  target_link_libraries(gui_test PRIVATE parallax_ui parallax_testlib Qt5::Test)
  vtk_module_autoinit(TARGETS gui_test MODULES VTK::RenderingOpenGL2 VTK::InteractionStyle VTK::GUISupportQt)
  add_dependencies(gui_test parallax-cli)
  find_program(XVFB_RUN xvfb-run)
  if(XVFB_RUN)
    add_test(NAME gui_test COMMAND ${XVFB_RUN} -a -s "-screen 0 1600x1200x24" $<TARGET_FILE:gui_test>)
  else()
    add_test(NAME gui_test COMMAND $<TARGET_FILE:gui_test>)
  endif()
  # Qt Test stops a test function after 5 minutes by default; a slow 2-core machine needs more for
  # the ones that run the whole pipeline.
  set_tests_properties(gui_test PROPERTIES TIMEOUT 1500 ENVIRONMENT "QTEST_FUNCTION_TIMEOUT=900000")
endif()

# The offscreen renderer with DISPLAY unset, on a real model.
parallax_test(render_offscreen_test integration/test_render_offscreen.cpp)
add_dependencies(render_offscreen_test parallax-cli)

# The Debian package: built, installed with apt, run (builds a second, generic-CPU tree).
add_test(NAME package_deb_test COMMAND ${PROJECT_SOURCE_DIR}/packaging/deb-test.sh)
set_tests_properties(package_deb_test PROPERTIES TIMEOUT 2400 RUN_SERIAL TRUE)

# Dense reconstruction: the sample's true surface, resume after a kill, COLMAP reading our maps.
parallax_test(dense_test integration/test_dense.cpp)
add_dependencies(dense_test parallax-cli)
set_tests_properties(dense_test PROPERTIES TIMEOUT 1200)
parallax_test(surface_test integration/test_surface.cpp)
add_dependencies(surface_test parallax-cli)
set_tests_properties(surface_test PROPERTIES TIMEOUT 1200)
# DatasetDenseLong.* (the Strecha sets from photos through dense and texture) is a bench: tests/bench/dense_long.sh.
parallax_test(dataset_dense_test integration/test_datasets_dense.cpp FILTER -DatasetDenseLong.*)
set_tests_properties(dataset_dense_test PROPERTIES TIMEOUT 2400)

# Crash safety: seeded SIGKILLs in every stage, one writer per project, `check`.
parallax_test(crash_safety_test integration/test_crash_safety.cpp)
target_link_libraries(crash_safety_test PRIVATE PkgConfig::SQLITE3)
add_dependencies(crash_safety_test parallax-cli)
set_tests_properties(crash_safety_test PROPERTIES TIMEOUT 1200)

# Hostile inputs and scarce resources (a full disk and a read-only folder need root for a tmpfs).
find_package(JPEG REQUIRED)
find_package(ZLIB REQUIRED)
parallax_test(hostile_input_test integration/test_hostile_input.cpp)
target_link_libraries(hostile_input_test PRIVATE PkgConfig::SQLITE3 JPEG::JPEG ZLIB::ZLIB)
add_dependencies(hostile_input_test parallax-cli)
set_tests_properties(hostile_input_test PROPERTIES TIMEOUT 1200)

# The stereo rig: Middlebury disparity, KITTI odometry fused and checked against later frames.
parallax_test(dataset_stereo_test integration/test_datasets_stereo.cpp FILTER -DatasetStereoLong.*)
add_dependencies(dataset_stereo_test parallax-cli)
set_tests_properties(dataset_stereo_test PROPERTIES TIMEOUT 1200)

# The Slurm executor on a one-node cluster the test starts (root and slurm-wlm needed; CI has both).
parallax_test(slurm_test integration/test_slurm.cpp)
target_link_libraries(slurm_test PRIVATE PkgConfig::SQLITE3)
add_dependencies(slurm_test parallax-cli)
set_tests_properties(slurm_test PROPERTIES TIMEOUT 900 RUN_SERIAL TRUE)

# The house rules, checked on the sources: the layers of core/ (a deliberate upward include must be
# refused; the real tree is checked at configure) and no function over 120 lines.
add_test(NAME house_layers_test COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/house/layers_test.sh)
add_test(NAME house_function_length_test COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/house/function_length_test.sh)
