projmark_module(scenes
  SOURCES marker.cpp coded_marker.cpp
  DEPS projmark_core projmark_opencv Eigen3::Eigen
  TESTS marker_test.cpp coded_marker_test.cpp)
