# The planner: the paper's flows pulled back through g^{-1} (Thm 1, S8, Thm 2),
# all-pairs planning on them, and the sphere-world planners (issue 26: shortest
# z-paths among disks, the navigation-function feedback). Layering (one way):
# geometry/ and src/ below planner/ below verify/ below reports/ below api/
# below cli/. planner/ sits under verify/ because the proofs use its
# trajectories (verify/moving_goal.h bounds the moving-goal plan); so planner/
# includes only src/ and geometry/, and the certified planning (a certificate
# read and re-proved, starts and goals proved in X', the Thm 2 bound, the
# verdict and the outputs) is the job api/plan_job.h. The list of sources is
# plain, one a line.
add_library(diffeocert_planner STATIC
  trajectories.cpp
  pair_blocks.cpp
  all_pairs.cpp
  sphere_world_feedback.cpp
  sphere_world_paths.cpp
  speed_limit.cpp
)
target_include_directories(diffeocert_planner PUBLIC
  $<BUILD_INTERFACE:${DIFFEOCERT_INCLUDE_ROOT}> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(diffeocert_planner
  PUBLIC diffeocert_core diffeocert_geometry Eigen3::Eigen
  PRIVATE TBB::tbb)
