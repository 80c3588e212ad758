# verbd_sim: the Wubble World 2-D — Box2D world, relations, scenarios,
# validators, scripted teacher (DESIGN.md §2).
find_package(box2d REQUIRED)
find_package(yaml-cpp REQUIRED)
add_library(verbd_sim STATIC
  action.cpp relations.cpp scenario.cpp scenario_yaml.cpp world.cpp trajectory.cpp
  validators.cpp generator.cpp teacher.cpp tracks.cpp horizon.cpp)
target_include_directories(verbd_sim PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(verbd_sim PUBLIC verbd_qual nlohmann_json::nlohmann_json PRIVATE box2d::box2d yaml-cpp)
