# server/jobs/: the daemon's job runners (execution jobs, the trainer): queues, worker
# threads, event logs. Speaks no HTTP: it may include storage/ and core/ only.
add_library(verbd_jobs STATIC event_log.cpp executions.cpp heap_trim.cpp trainer.cpp)
target_link_libraries(verbd_jobs PUBLIC verbd_storage verbd_plan verbd_sim nlohmann_json::nlohmann_json Threads::Threads)
