# hitf_perception: detections from the desk camera (oracle backend for now).
add_library(hitf_perception perception_oracle.cc)
target_include_directories(hitf_perception PUBLIC ${HITF_SOURCE_ROOT}/src ${HITF_SOURCE_ROOT})
target_link_libraries(hitf_perception PUBLIC hitf_common hitf_sim PRIVATE opencv_imgproc)
