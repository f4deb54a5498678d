# eval/: detection, matching (paper Sect. 3.4), metrics, tables, plots,
# overlays, feature extraction. Depends on core/ (which reads and writes COCO)
# and OpenCV only, so it can score any COCO set. `projmark experiment`'s command
# line is in app/ (it also submits to Slurm through farm/).
projmark_module(eval
  SOURCES matching.cpp metrics.cpp tables.cpp plots.cpp overlay.cpp detector.cpp
          feature_extraction.cpp cli_common.cpp cli_detect.cpp cli_eval.cpp
          experiment_spec.cpp experiment.cpp experiment_report.cpp refinement.cpp
          window_contrast.cpp
  DEPS projmark_core projmark_opencv nlohmann_json::nlohmann_json CLI11::CLI11
  TESTS matching_test.cpp metrics_test.cpp plots_test.cpp detector_test.cpp
        feature_extraction_test.cpp experiment_test.cpp refinement_test.cpp
        window_contrast_test.cpp)
projmark_command(detect runDetect "run a cascade on images or a COCO set, write COCO results and overlays")
projmark_command(eval runEval "score detections on a COCO set: recall/precision/F1 tables, plots")
