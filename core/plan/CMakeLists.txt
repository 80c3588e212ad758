add_library(verbd_plan INTERFACE)
target_link_libraries(verbd_plan INTERFACE verbd_qual Threads::Threads)
