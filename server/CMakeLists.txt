add_library(verbd_cli STATIC classify_cv_command.cpp recognize_eval_command.cpp execute_eval_command.cpp teach_experiment_command.cpp execute_command.cpp simulate_command.cpp
  atomic_file.cpp progress_bar.cpp child_run.cpp)
target_link_libraries(verbd_cli PUBLIC verbd_teach verbd_sim CLI11::CLI11)

# `verbd serve`: the daemon (config, JSON logging, signals) on the REST API.
find_package(spdlog REQUIRED)
add_library(verbd_serve STATIC serve_command.cpp worker_command.cpp serve_config.cpp process_start.cpp json_log.cpp http_server.cpp request_stream.cpp)
target_link_libraries(verbd_serve PUBLIC verbd_api CLI11::CLI11 spdlog::spdlog Threads::Threads)
target_link_libraries(verbd_cli PUBLIC verbd_serve)

# The process-wide settings main() opts into (process_tuning.h). A library of
# its own: only programs that call tune_process() link its gettimeofday.
add_library(verbd_process STATIC process_tuning.cpp)
target_include_directories(verbd_process PUBLIC ${PROJECT_SOURCE_DIR})

add_executable(verbd main.cpp)
target_link_libraries(verbd PRIVATE verbd_cli verbd_process)
