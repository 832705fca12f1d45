# The example policies of tools/policies/ that need building (the Python one runs as it is).
add_executable(nearest_neighbour nearest_neighbour.cc)
target_link_libraries(nearest_neighbour PRIVATE nlohmann_json::nlohmann_json)
