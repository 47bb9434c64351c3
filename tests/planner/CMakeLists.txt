# The planner library (planner/): the flows' trajectories against closed forms
# and the closed loop, and all-pairs planning against dense sampling.
diffeocert_add_test(planner_tests
  SOURCES trajectories_test.cpp all_pairs_test.cpp
  LIBS diffeocert_planner diffeocert_geometry diffeocert_core nlohmann_json::nlohmann_json TBB::tbb)
