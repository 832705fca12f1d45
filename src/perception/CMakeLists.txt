# hitf_perception: detections from one RGB-D frame of the desk camera (embedded, onnx, oracle).
# It sees frames and the desk geometry only: no simulator here.
add_library(hitf_perception perception.cc desk_vision.cc perception_embedded.cc perception_onnx.cc onnx_decode.cc perception_oracle.cc)
target_include_directories(hitf_perception PUBLIC ${HITF_SOURCE_ROOT}/src ${HITF_SOURCE_ROOT})
target_link_libraries(hitf_perception PUBLIC hitf_common hitf_geometry opencv_core PRIVATE hitf_dnn opencv_imgproc opencv_dnn opencv_imgcodecs)
