# The fuzz harnesses: one per parser, tests/fuzz/<name>_fuzz.cpp, each
# defining LLVMFuzzerTestOneInput, with seeds in corpus/<name>/.
# - With -DVERBD_FUZZ=ON (clang; `make fuzz`, a separate build folder) each
#   becomes a libFuzzer binary <name>_fuzz, the whole project built with
#   -fsanitize=fuzzer-no-link,address,undefined (root CMakeLists.txt).
# - In the normal test build each is linked with replay_main.cpp as
#   <name>_fuzz_replay and run as the ctest test fuzz_<name> (label fuzz):
#   the seeds, then ~3 s of random mutations of them.
set(VERBD_FUZZ_HARNESSES
  lisp states fluents tracks ndjson scenario_yaml scenario_json
  signature_json vfsm_json ml_model_json api_keys http)
# What each links: the lowest layer that holds its parser (the rest: verbd_api).
set(VERBD_FUZZ_LIBS_lisp verbd_qual)
set(VERBD_FUZZ_LIBS_scenario_yaml verbd_sim)
set(VERBD_FUZZ_LIBS_scenario_json verbd_sim)
set(VERBD_FUZZ_LIBS_signature_json verbd_learn)
set(VERBD_FUZZ_LIBS_vfsm_json verbd_learn)
set(VERBD_FUZZ_LIBS_ml_model_json verbd_learn)
# The HTTP harnesses go through the daemon's transport (server/http_server.h).
set(VERBD_FUZZ_LIBS_http verbd_serve)
set(VERBD_FUZZ_LIBS_ndjson verbd_serve)
foreach(h IN LISTS VERBD_FUZZ_HARNESSES)
  if(NOT DEFINED VERBD_FUZZ_LIBS_${h})
    set(VERBD_FUZZ_LIBS_${h} verbd_api)
  endif()
endforeach()

if(VERBD_FUZZ)
  set(fuzzers)
  foreach(h IN LISTS VERBD_FUZZ_HARNESSES)
    add_executable(${h}_fuzz ${h}_fuzz.cpp)
    target_link_libraries(${h}_fuzz PRIVATE ${VERBD_FUZZ_LIBS_${h}})
    target_link_options(${h}_fuzz PRIVATE -fsanitize=fuzzer)
    list(APPEND fuzzers ${h}_fuzz)
  endforeach()
  add_custom_target(fuzzers DEPENDS ${fuzzers})
else()
  add_library(verbd_fuzz_replay_main OBJECT replay_main.cpp)
  foreach(h IN LISTS VERBD_FUZZ_HARNESSES)
    add_executable(${h}_fuzz_replay ${h}_fuzz.cpp $<TARGET_OBJECTS:verbd_fuzz_replay_main>)
    target_link_libraries(${h}_fuzz_replay PRIVATE ${VERBD_FUZZ_LIBS_${h}})
    add_test(NAME fuzz_${h} COMMAND ${h}_fuzz_replay --seconds 3 ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${h}
             WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
    set_tests_properties(fuzz_${h} PROPERTIES LABELS fuzz TIMEOUT 120)
  endforeach()
endif()
