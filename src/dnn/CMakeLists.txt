# hitf_dnn: ONNX models through OpenCV DNN, with errors naming the file (perception, identity).
add_library(hitf_dnn dnn.cc)
target_include_directories(hitf_dnn PUBLIC ${HITF_SOURCE_ROOT}/src)
target_link_libraries(hitf_dnn PUBLIC hitf_common opencv_core opencv_dnn)
