# The thin command-line front end: parses flags, calls the libraries, maps
# errors to the documented exit codes.
add_executable(diffeocert
  main.cpp
  cli_support.cpp
  model_commands.cpp
  certify_command.cpp
  train_command.cpp
  evaluate_command.cpp
  plan_command.cpp
  report_command.cpp
  progress_reporter.cpp
  merge_command.cpp
)
target_include_directories(diffeocert PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(diffeocert PRIVATE diffeocert_api diffeocert_planner diffeocert_train diffeocert_reports diffeocert_verify diffeocert_geometry diffeocert_core TBB::tbb nlohmann_json::nlohmann_json)
if(TARGET CLI11::CLI11)
  target_link_libraries(diffeocert PRIVATE CLI11::CLI11)
endif()
