add_library(verbd_recognize STATIC attribution.cpp binding_search.cpp compiled_vfsm.cpp contact_rule.cpp recognizer.cpp)
target_link_libraries(verbd_recognize PUBLIC verbd_learn)
