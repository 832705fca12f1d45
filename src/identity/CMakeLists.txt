# hitf_identity: the active user (oracle backend for now).
add_library(hitf_identity identity_oracle.cc)
target_include_directories(hitf_identity PUBLIC ${HITF_SOURCE_ROOT}/src ${HITF_SOURCE_ROOT})
target_link_libraries(hitf_identity PUBLIC hitf_common hitf_sim)
