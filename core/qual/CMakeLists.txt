add_library(verbd_qual STATIC
  symbol_table.cpp proposition.cpp state.cpp fluent.cpp allen.cpp lisp_reader.cpp)
target_include_directories(verbd_qual PUBLIC ${PROJECT_SOURCE_DIR})
target_sources(verbd_qual PRIVATE label.cpp relational_trace.cpp utf8.cpp)
