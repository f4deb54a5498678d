projmark_module(trainer
  SOURCES integral.cpp haar_features.cpp lbp_features.cpp samples.cpp background_reader.cpp createsamples.cpp boost.cpp cascade.cpp mining.cpp train.cpp drawn_markers.cpp flags.cpp
    cli_train.cpp cli_createsamples.cpp
  DEPS projmark_core projmark_opencv TBB::tbb
  TESTS integral_test.cpp haar_features_test.cpp createsamples_test.cpp lbp_test.cpp boost_test.cpp cascade_test.cpp
    more_negatives_test.cpp mining_test.cpp)
projmark_command(train trainCommand "train a Haar or LBP cascade (opencv_traincascade's flags)")
projmark_command(createsamples createSamplesCommand "make positive samples: info crops, distorted markers, test images, .vec mosaics (opencv_createsamples)")
