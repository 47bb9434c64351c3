# Planners beside verify/: the sphere-world shortest paths and their pull-back
# through g^{-1} (issue 26). Below verify/ in the layering: needs only the core.
add_library(diffeocert_planner STATIC
  sphere_world_feedback.cpp
  sphere_world_paths.cpp
)
target_link_libraries(diffeocert_planner PUBLIC diffeocert_core TBB::tbb)
