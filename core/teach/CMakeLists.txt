add_library(verbd_teach STATIC classify_cv.cpp classify_pool.cpp reference_figures.cpp synthetic.cpp demonstrations.cpp recognize_eval.cpp execute_eval.cpp teaching.cpp teach_model.cpp teach_experiment.cpp learning_curve.cpp figure.cpp)
target_link_libraries(verbd_teach PUBLIC verbd_learn verbd_recognize verbd_plan verbd_sim Threads::Threads)
