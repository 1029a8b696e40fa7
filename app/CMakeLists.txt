add_executable(parallax-cli cli/main.cpp cli/progress_printer.cpp cli/stage_flags.cpp cli/commands.cpp)
target_compile_options(parallax-cli PRIVATE ${PARALLAX_OPT_FLAGS} -Wall -Wextra -Wno-unused-parameter)
target_link_libraries(parallax-cli PRIVATE parallax_core CLI11::CLI11)
install(TARGETS parallax-cli RUNTIME DESTINATION bin)
