add_library(verbd_teach STATIC classify_cv.cpp synthetic.cpp)
target_link_libraries(verbd_teach PUBLIC verbd_learn Threads::Threads)
