# verbd_plan: UCT (header-only, generic) and the combined world × VFSM MDP.
add_library(verbd_plan STATIC verb_mdp.cpp)
target_link_libraries(verbd_plan PUBLIC verbd_recognize verbd_sim Threads::Threads)
