add_library(verbd_learn STATIC alignment.cpp lcs.cpp signature.cpp knn.cpp vfsm.cpp ml_model.cpp)
target_link_libraries(verbd_learn PUBLIC verbd_qual nlohmann_json::nlohmann_json)
target_sources(verbd_learn PRIVATE training.cpp)  # the one training recipe
