add_library(verbd_learn STATIC alignment.cpp lcs.cpp token_counts.cpp signature.cpp contrast.cpp knn.cpp vfsm.cpp vfsm_core_learner.cpp vfsm_signature_learner.cpp vfsm_json.cpp vfsm_dot.cpp ml_model.cpp)
target_link_libraries(verbd_learn PUBLIC verbd_qual nlohmann_json::nlohmann_json)
target_sources(verbd_learn PRIVATE training.cpp)  # the one training recipe
