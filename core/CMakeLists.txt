# core/: the method, pure C++ — no HTTP, no SQL, no global state.
add_subdirectory(qual)
add_subdirectory(sim)
add_subdirectory(learn)
add_subdirectory(recognize)
add_subdirectory(plan)
add_subdirectory(teach)
