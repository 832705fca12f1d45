# hitf_geometry: desk, regions, footprints, cameras and (de)projection (Eigen only).
add_library(hitf_geometry geometry.cc)
target_include_directories(hitf_geometry PUBLIC ${HITF_SOURCE_ROOT}/src)
target_link_libraries(hitf_geometry PUBLIC Eigen3::Eigen)
