add_library(verbd_recognize STATIC compiled_vfsm.cpp recognizer.cpp)
target_link_libraries(verbd_recognize PUBLIC verbd_learn)
