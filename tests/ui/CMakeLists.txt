# Browser tests of the web UI (issue #19): node's test runner, Playwright
# (tests/ui/node_modules, installed by deploy/install-deps.sh from the
# lockfile) and Debian's Chromium against a real daemon per test. Exit 77
# (Chromium cannot start) is a SKIP with the reason in the output.
# Screenshots: ${CMAKE_BINARY_DIR}/tests/ui/screenshots/.
find_program(VERBD_NODE node)
if(NOT VERBD_NODE)
  message(FATAL_ERROR "node is missing: run deploy/install-deps.sh (the UI tests need Node.js)")
endif()
file(GLOB VERBD_UI_TESTS CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*.test.mjs")
foreach(t IN LISTS VERBD_UI_TESTS)
  get_filename_component(name "${t}" NAME_WE)
  add_test(NAME ui_${name} COMMAND ${VERBD_NODE} --test-reporter=spec ${t}
           WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
  set_tests_properties(ui_${name} PROPERTIES LABELS ui TIMEOUT 300 SKIP_RETURN_CODE 77
    ENVIRONMENT "VERBD_BIN=$<TARGET_FILE:verbd>;VERBD_UI_SCREENSHOTS=${CMAKE_BINARY_DIR}/tests/ui/screenshots;VERBD_SHARED_DATA=${VERBD_SHARED_DATA}")
endforeach()
