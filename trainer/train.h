// The cascade trainer as a pure function of in-memory data and parameters
// (Viola & Jones 2001/2004): stage after stage, re-filter the positives
// through the cascade so far, mine negatives that it still accepts from the
// backgrounds, and boost a stage on them. Files (params.xml, stageN.xml,
// cascade.xml) are written by the caller from the callbacks; see cli_train.cpp.
//
// Stopping, as opencv_traincascade does it but never by hanging:
//   Completed            numStages stages trained
//   FalseAlarmReached    the acceptance ratio of the backgrounds is at or below
//                        maxFalseAlarm^numStages / maxDepth (the target)
//   AcceptanceRatioBreak acceptance ratio below -acceptanceRatioBreakValue
//   OutOfNegatives       the backgrounds have fewer than numNeg windows the
//                        cascade accepts (the message gives the ratio reached)
//   OutOfPositives       fewer than numPos positives pass the cascade
//
// Hard-negative bootstrapping (Sung & Poggio 1998, Viola & Jones 2004): when
// mining for a stage finds fewer than numNeg windows the cascade accepts and
// has scanned fewer than numNeg / target windows (so more backgrounds could
// still fill the stage, or show the target reached with enough windows seen),
// TrainCallbacks::moreBackgrounds is asked for round 1, 2, ... of further
// backgrounds. They are appended to the list for this and every later stage
// and the stage's mining runs again; the rounds end when mining is satisfied
// or the callback returns none, and then the stop rules above apply. Without
// the callback training is what it was without bootstrapping, byte for byte.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "core/enum_names.h"
#include "trainer/cascade.h"

namespace projmark::trainer {

enum class StopReason {
  Completed,
  FalseAlarmReached,
  AcceptanceRatioBreak,
  OutOfNegatives,
  OutOfPositives
};
inline constexpr EnumNames<StopReason, 5> kStopReasonNames{
    "stop reason",
    {{{StopReason::Completed, "completed"},
      {StopReason::FalseAlarmReached, "false-alarm-target-reached"},
      {StopReason::AcceptanceRatioBreak, "acceptance-ratio-break"},
      {StopReason::OutOfNegatives, "out-of-negatives"},
      {StopReason::OutOfPositives, "out-of-positives"}}}};
inline std::string_view stopReasonName(StopReason r) {
  return kStopReasonNames.name(r);
}

struct StageReport {
  int index = 0;
  int weakCount = 0;
  double hitRate = 0, falseAlarm = 0;  // on the stage's own training samples
  double acceptanceRatio = 0;          // of the background windows before this stage
  int positives = 0, positivesConsumed = 0;
  int negatives = 0;
  std::uint64_t negWindowsScanned = 0, negWindowsAccepted = 0;
  double miningSeconds = 0, boostSeconds = 0, seconds = 0;
  double precalcSeconds = 0;  // part of boostSeconds: the stage's feature matrix
};

struct TrainCallbacks {
  std::function<void(const std::string&)> log;
  std::function<void(int stage, const StageProgress&)> weak;
  // Called after each stage; the caller writes stageN.xml here.
  std::function<void(const StageReport&, const std::vector<Stage>&)> stageDone;
  // Hard-negative bootstrapping: more marker-free CV_8UC1 backgrounds for
  // round `round` (1, 2, ... over the whole training), or none to end the
  // rounds. For the same round it must return the same images (a resumed run
  // asks again), so that the same seed trains the same cascade. Empty: off.
  std::function<std::vector<cv::Mat>(int round)> moreBackgrounds;
};

// One round of bootstrapping, as the stage's mining saw it before and after.
struct BackgroundRound {
  int round = 0;                                // 1, 2, ...
  int stage = 0;                                // the stage whose mining ran short
  int images = 0;                               // backgrounds the round added
  int negativesBefore = 0, negativesAfter = 0;  // windows mined for the stage (numNeg at most)
  std::uint64_t acceptedBefore = 0, acceptedAfter = 0;  // background windows the cascade accepts
  std::uint64_t scannedBefore = 0, scannedAfter = 0;
  double ratioBefore = 0, ratioAfter = 0;  // acceptance ratio
};

struct TrainOptions {
  int numStages = 20;
  double acceptanceRatioBreakValue = -1;
  // Train at most this many new stages in this call (-1: no limit); the
  // false alarm target still derives from numStages. For short benchmark runs
  // and tests; the result's reason is then Completed.
  int maxNewStages = -1;
};

struct TrainResult {
  std::vector<Stage> stages;
  StopReason reason = StopReason::Completed;
  std::string message;  // why it stopped, with the numbers
  std::vector<StageReport> reports;
  double lastAcceptanceRatio = 1;
  std::vector<BackgroundRound> rounds;  // bootstrapping rounds, in order
  int backgrounds = 0;                  // background images at the end (with the rounds')
};

// `positives`: CV_8UC1 samples of the window size (rotation augmentation is
// applied here from params.projmark); `backgrounds`: CV_8UC1 images without
// markers. `done` holds stages already trained (resume); training continues
// after them (a resumed run asks for the bootstrapping rounds again as it
// mines, and so reaches the backgrounds the interrupted run had).
TrainResult trainCascade(const std::vector<cv::Mat>& positives,
                         const std::vector<cv::Mat>& backgrounds, const CascadeParams& params,
                         const TrainOptions& options, std::vector<Stage> done = {},
                         const TrainCallbacks& callbacks = {});

}  // namespace projmark::trainer
