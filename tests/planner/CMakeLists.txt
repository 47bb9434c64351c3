diffeocert_add_test(planner_tests
  SOURCES sphere_world_paths_test.cpp sphere_world_feedback_test.cpp
  LIBS diffeocert_planner diffeocert_core TBB::tbb)
