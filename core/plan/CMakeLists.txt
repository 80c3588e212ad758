# verbd_plan: UCT (header-only, generic), the combined world × VFSM MDP, and
# the ML baseline's look-ahead planner.
add_library(verbd_plan STATIC verb_mdp.cpp ml_planner.cpp)
target_link_libraries(verbd_plan PUBLIC verbd_learn verbd_recognize verbd_sim Threads::Threads)
