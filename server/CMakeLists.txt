add_library(verbd_cli STATIC classify_cv_command.cpp recognize_eval_command.cpp execute_eval_command.cpp simulate_command.cpp)
target_link_libraries(verbd_cli PUBLIC verbd_teach verbd_sim CLI11::CLI11)

add_executable(verbd main.cpp)
target_link_libraries(verbd PRIVATE verbd_cli)
