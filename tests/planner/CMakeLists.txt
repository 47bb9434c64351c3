# The planner library (planner/): the flows' trajectories against closed forms
# and the closed loop, all-pairs planning against dense sampling, and the
# sphere-world paths and feedback against closed forms and dense sampling.
diffeocert_add_test(planner_tests
  SOURCES trajectories_test.cpp all_pairs_test.cpp sphere_world_paths_test.cpp sphere_world_feedback_test.cpp
    speed_limit_test.cpp
  LIBS diffeocert_planner diffeocert_geometry diffeocert_core nlohmann_json::nlohmann_json TBB::tbb)
