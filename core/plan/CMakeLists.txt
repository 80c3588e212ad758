# verbd_plan: UCT (header-only, generic), the combined world × VFSM MDP, and
# the ML baseline's look-ahead planner, and execute_verb choosing between them.
add_library(verbd_plan STATIC verb_mdp.cpp ml_planner.cpp execute.cpp)
target_link_libraries(verbd_plan PUBLIC verbd_learn verbd_recognize verbd_sim Threads::Threads)
