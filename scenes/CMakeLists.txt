projmark_module(scenes
  SOURCES marker.cpp coded_marker.cpp marker_placement.cpp scene.cpp
  DEPS projmark_core projmark_opencv Eigen3::Eigen
  TESTS marker_test.cpp coded_marker_test.cpp marker_placement_test.cpp scene_test.cpp)
