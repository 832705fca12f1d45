# hitf_identity: who sits at the desk, from face-camera frames (embedded, sface, oracle), with the
# temporal vote. It sees frames only: no simulator here.
add_library(hitf_identity identity.cc identity_embedded.cc identity_sface.cc identity_oracle.cc)
target_include_directories(hitf_identity PUBLIC ${HITF_SOURCE_ROOT}/src ${HITF_SOURCE_ROOT})
target_link_libraries(hitf_identity PUBLIC hitf_common opencv_core PRIVATE hitf_dnn opencv_imgproc opencv_dnn opencv_objdetect)
