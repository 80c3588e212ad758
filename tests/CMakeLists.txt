# One GoogleTest binary per module, built from tests/<module>/*_test.cpp;
# ctest runs them all. Tests that read the authors' data get its folder as
# VERBD_SHARED_DATA and skip with a message when it is absent.
# The limit of one test: 5 minutes, 15 in a sanitizer build, where the
# heaviest tests take 1.5–3 minutes on a 2-core machine (ClassifyParityTest
# on ww3d, the stream batches of limits_test) and a slower machine must not
# time them out.
if(CMAKE_CXX_FLAGS MATCHES "-fsanitize")
  set(VERBD_TEST_TIMEOUT 900)
else()
  set(VERBD_TEST_TIMEOUT 300)
endif()

function(verbd_test module)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/*_test.cpp)
  if(NOT sources)
    return()
  endif()
  add_executable(${module}_test ${sources})
  target_link_libraries(${module}_test PRIVATE GTest::gtest_main GTest::gmock ${ARGN})
  target_include_directories(${module}_test PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(${module}_test PRIVATE VERBD_SHARED_DATA="${VERBD_SHARED_DATA}")
  # A test that hangs fails after VERBD_TEST_TIMEOUT instead of stalling the suite.
  gtest_discover_tests(${module}_test DISCOVERY_TIMEOUT 60 PROPERTIES LABELS ${module} TIMEOUT ${VERBD_TEST_TIMEOUT})
endfunction()

verbd_test(qual verbd_qual)
verbd_test(sim verbd_sim)
verbd_test(learn verbd_learn)
verbd_test(teach verbd_teach)
verbd_test(recognize verbd_recognize)
verbd_test(plan verbd_teach)
verbd_test(storage verbd_storage)
verbd_test(api verbd_api)
verbd_test(jobs verbd_jobs)
verbd_test(cli nlohmann_json::nlohmann_json)
if(TARGET cli_test)
  # Runs the verbd binary as a user would.
  add_dependencies(cli_test verbd)
  target_compile_definitions(cli_test PRIVATE VERBD_BINARY="$<TARGET_FILE:verbd>")
  # process_tuning_test opts in as verbd does and checks the clocks.
  find_package(spdlog REQUIRED)
  target_link_libraries(cli_test PRIVATE verbd_process verbd_cli sqlite3 spdlog::spdlog)
endif()
verbd_test(integration verbd_api verbd_teach verbd_serve)
if(TARGET integration_test)
  # The integration tests start the real daemon and speak HTTP to it.
  add_dependencies(integration_test verbd)
  target_compile_definitions(integration_test PRIVATE VERBD_BINARY="$<TARGET_FILE:verbd>"
                                                     VERBD_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_link_libraries(integration_test PRIVATE z)
endif()

# The PostgreSQL variants (issue #20): the storage, jobs (the trainer on a
# store) and integration tests again,
# each with VERBD_TEST_POSTGRES naming a throwaway cluster that the
# postgres_start fixture starts (tests/support/pg_cluster.sh: initdb under
# the build tree, a Unix socket in its folder, no TCP port) and postgres_stop
# stops, whatever the tests did. Labelled `postgres` (ctest -L postgres runs
# them alone) and named pg.<Suite>.<Test>. Without the server binaries at
# configure time the variants are not registered and postgres_start reports
# itself skipped, saying why.
find_package(PkgConfig REQUIRED)
pkg_check_modules(VERBD_TEST_LIBPQ REQUIRED IMPORTED_TARGET libpq)
foreach(t storage_test jobs_test integration_test)
  if(TARGET ${t})
    target_link_libraries(${t} PRIVATE PkgConfig::VERBD_TEST_LIBPQ)
  endif()
endforeach()
set(VERBD_PG_CLUSTER ${CMAKE_CURRENT_SOURCE_DIR}/support/pg_cluster.sh)
set(VERBD_PG_DIR ${CMAKE_BINARY_DIR}/pg)
execute_process(COMMAND bash ${VERBD_PG_CLUSTER} bindir OUTPUT_VARIABLE VERBD_PG_BINDIR
                OUTPUT_STRIP_TRAILING_WHITESPACE RESULT_VARIABLE VERBD_PG_MISSING)
execute_process(COMMAND bash ${VERBD_PG_CLUSTER} uri ${VERBD_PG_DIR} OUTPUT_VARIABLE VERBD_PG_URI
                OUTPUT_STRIP_TRAILING_WHITESPACE)
add_test(NAME postgres_start COMMAND bash ${VERBD_PG_CLUSTER} start ${VERBD_PG_DIR})
add_test(NAME postgres_stop COMMAND bash ${VERBD_PG_CLUSTER} stop ${VERBD_PG_DIR})
set_tests_properties(postgres_start PROPERTIES FIXTURES_SETUP postgres LABELS postgres TIMEOUT 120
                                               SKIP_RETURN_CODE 77)
set_tests_properties(postgres_stop PROPERTIES FIXTURES_CLEANUP postgres LABELS postgres TIMEOUT 60)
if(VERBD_PG_MISSING)
  message(STATUS "PostgreSQL server binaries not found: the PostgreSQL test variants are not registered "
                 "(deploy/install-deps.sh installs the postgresql package)")
else()
  message(STATUS "PostgreSQL test variants: ${VERBD_PG_BINDIR}, cluster in ${VERBD_PG_DIR}")
  foreach(t storage_test jobs_test integration_test)
    if(TARGET ${t})
      gtest_discover_tests(${t} TEST_PREFIX "pg." DISCOVERY_TIMEOUT 60
        PROPERTIES LABELS postgres TIMEOUT ${VERBD_TEST_TIMEOUT} FIXTURES_REQUIRED postgres
                   ENVIRONMENT "VERBD_TEST_POSTGRES=${VERBD_PG_URI}")
    endif()
  endforeach()
  # Issue #20's multi-process run (tests/soak/multi_process.py, its own
  # cluster): two replicas, three workers, 200 jobs, a worker SIGKILLed and a
  # replica restarted; every job ends once, no acknowledged upload is lost.
  # Skipped (77) without the authors' data.
  add_test(NAME soak_multi_process
           COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/soak/multi_process.py --verbd $<TARGET_FILE:verbd>)
  set_tests_properties(soak_multi_process PROPERTIES LABELS "soak;postgres" TIMEOUT 900 SKIP_RETURN_CODE 77
                       ENVIRONMENT "VERBD_DATA=${VERBD_SHARED_DATA}")
endif()

# The deployment files (deploy/compose*.yaml, deploy/k8s/) against this
# build: its flags (`verbd serve --help`), routes and the Dockerfile.
find_package(yaml-cpp REQUIRED)
verbd_test(deploy verbd_api yaml-cpp)
if(TARGET deploy_test)
  add_dependencies(deploy_test verbd)
  target_compile_definitions(deploy_test PRIVATE VERBD_BINARY="$<TARGET_FILE:verbd>"
                                                VERBD_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()

# The SQLite VFS that injects write, sync and full-disk faults
# (tests/support/fault_vfs.h), for the storage and integration fault tests.
add_library(verbd_fault_vfs STATIC support/fault_vfs.cpp)
target_include_directories(verbd_fault_vfs PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(verbd_fault_vfs PUBLIC sqlite3)
foreach(t storage_test integration_test jobs_test)
  if(TARGET ${t})
    target_link_libraries(${t} PRIVATE verbd_fault_vfs)
  endif()
endforeach()

if(VERBD_BENCH)
  add_subdirectory(bench)
endif()

# The layering check (tests/layering/check_layering.py): no file includes a
# layer above its own (server -> api -> server/jobs -> storage -> core), and
# core includes no HTTP, SQL or logging library. The second test checks the
# checker on a temporary tree with one violation per rule.
find_package(Python3 REQUIRED COMPONENTS Interpreter)
add_test(NAME layering
         COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/layering/check_layering.py
                 --root ${PROJECT_SOURCE_DIR})
add_test(NAME layering_self_test
         COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/layering/check_layering.py --self-test)
set_tests_properties(layering layering_self_test PROPERTIES LABELS layering TIMEOUT 60)

# The Python client (clients/python): its unittest suite and examples against
# real daemons started from this build's verbd, and an offline
# `pip install clients/python` into a temporary venv.
add_test(NAME python_client
         COMMAND Python3::Interpreter ${PROJECT_SOURCE_DIR}/clients/python/tests/run_tests.py)
add_test(NAME python_client_install
         COMMAND Python3::Interpreter ${PROJECT_SOURCE_DIR}/clients/python/tests/install_test.py)
set_tests_properties(python_client python_client_install PROPERTIES LABELS python TIMEOUT 180
  ENVIRONMENT "VERBD_BINARY=$<TARGET_FILE:verbd>;VERBD_SHARED_DATA=${VERBD_SHARED_DATA}")

# The web UI in a real browser (tests/ui).
add_subdirectory(ui)

# Every fuzz harness for a few seconds on its seeds (tests/fuzz; the clang
# libFuzzer build is `make fuzz`).
if(NOT VERBD_FUZZ)
  add_subdirectory(fuzz)
endif()
