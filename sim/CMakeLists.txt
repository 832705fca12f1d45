# hitf_sim: the only module that includes MuJoCo headers.
add_library(hitf_sim
  object_library.cc
  scene_manifest.cc
  face.cc
  world.cc
  mjcf_files.cc
  world_objects.cc
  arm.cc
  gl_context.cc
  renderer.cc
  frame_io.cc
  depth_noise.cc
  video.cc)
target_include_directories(hitf_sim PUBLIC ${HITF_SOURCE_ROOT})
target_link_libraries(hitf_sim
  PUBLIC hitf_common hitf_geometry Eigen3::Eigen opencv_core
  PRIVATE mujoco::mujoco opencv_imgproc opencv_imgcodecs opencv_videoio ${CMAKE_DL_LIBS})
