# Google Benchmark programs: `make bench` runs every bench_* binary.
find_package(benchmark REQUIRED)
function(verbd_bench name)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE benchmark::benchmark ${ARGN})
  target_compile_definitions(${name} PRIVATE VERBD_SHARED_DATA="${VERBD_SHARED_DATA}")
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/..)
endfunction()

verbd_bench(bench_learn verbd_teach)
verbd_bench(bench_sim verbd_sim verbd_process)
verbd_bench(bench_recognize verbd_recognize)
verbd_bench(bench_plan verbd_teach verbd_process)
verbd_bench(bench_training_read verbd_storage)
