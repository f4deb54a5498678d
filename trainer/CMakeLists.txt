projmark_module(trainer
  SOURCES integral.cpp haar_features.cpp samples.cpp boost.cpp cascade.cpp mining.cpp train.cpp drawn_markers.cpp
  DEPS projmark_core projmark_opencv TBB::tbb
  TESTS integral_test.cpp haar_features_test.cpp boost_test.cpp cascade_test.cpp)
