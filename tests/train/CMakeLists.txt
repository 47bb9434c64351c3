diffeocert_add_test(train_tests
  SOURCES
    bilipnet_gradient_test.cpp
    labelled_data_test.cpp
    data_generation_test.cpp
    trainer_test.cpp
    distortion_test.cpp
    training_controls_test.cpp
    effective_weights_test.cpp
    planner_measures_test.cpp
    sweep_test.cpp
    own_map_test.cpp
    sphere_world_training_test.cpp
  LIBS diffeocert_train PkgConfig::MATIO nlohmann_json::nlohmann_json)
# The shipped model's configuration is checked against the defaults.
target_compile_definitions(train_tests PRIVATE
  DIFFEOCERT_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}/../..")
