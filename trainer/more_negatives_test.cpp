// Hard-negative bootstrapping (TrainCallbacks::moreBackgrounds): a training
// that runs out of background windows asks for more and trains on; without the
// callback the cascades are the bytes they were before it existed.
#include <gtest/gtest.h>

#include <cstdio>

#include "core/sha256.h"
#include "trainer/cascade.h"
#include "trainer/test_data.h"
#include "trainer/train.h"

namespace projmark::trainer {
namespace {

CascadeParams smallParams(NegSampling sampling) {
  CascadeParams p = testing::smallParams({16, 16}, HaarMode::All);
  p.projmark.negSampling = sampling;
  return p;
}

const std::vector<cv::Mat>& positives() {
  static const auto p = testing::drawnPositives(DrawnShape::Square, {16, 16}, 270);
  return p;
}

const std::vector<cv::Mat>& backgrounds() {
  static const auto b = testing::drawnBackgrounds(DrawnShape::Square, {200, 150}, 8);
  return b;
}

// The fake supply: two drawn clutter images per round (their own seed per
// round), `rounds` rounds, recording the rounds asked for.
struct Supply {
  int rounds = 4;
  std::vector<int> asked;
  std::vector<cv::Mat> operator()(int round) {
    asked.push_back(round);
    if (round > rounds) return {};
    return testing::drawnBackgrounds(DrawnShape::Square, {200, 150}, 2, 100 + round);
  }
};

TrainCallbacks withSupply(Supply& supply) {
  TrainCallbacks cb;
  cb.moreBackgrounds = [&supply](int round) { return supply(round); };
  return cb;
}

std::string xml(const CascadeParams& p, const TrainResult& r) {
  return cascadeXml({p, r.stages});
}

// cascade_test.cpp's small cascade (3 of 20 stages), in both samplings: the
// SHA-256 of its cascade.xml as the trainer writes it without bootstrapping
// (dense: the bytes of a3e5851, before bootstrapping existed; traincascade:
// the stream that takes low-variance windows as traincascade does). A supply
// that is never needed is never asked and changes nothing either.
TEST(MoreNegatives, WithoutTheCallbackTheCascadeBytesAreUnchanged) {
  const std::pair<NegSampling, const char*> expected[] = {
      {NegSampling::Dense, "c706e99d3e6184ae572d9837fc9ee12b438f6d11fe0106d4c1e79520932bdd3b"},
      {NegSampling::Traincascade,
       "b1bebf542e62148d1d7960529d2b1d9a224afa3630dbcb57b788812d72740904"}};
  for (const auto& [sampling, hash] : expected) {
    const CascadeParams p = smallParams(sampling);
    TrainOptions o;
    o.numStages = 20;
    o.maxNewStages = 3;
    TrainResult r = trainCascade(positives(), backgrounds(), p, o);
    ASSERT_EQ(r.stages.size(), 3u) << r.message;
    EXPECT_EQ(sha256Hex(xml(p, r)), hash) << negSamplingName(sampling);
    EXPECT_TRUE(r.rounds.empty());
    EXPECT_EQ(r.backgrounds, 8);
    Supply supply;
    TrainResult s = trainCascade(positives(), backgrounds(), p, o, {}, withSupply(supply));
    EXPECT_TRUE(supply.asked.empty());
    EXPECT_EQ(xml(p, s), xml(p, r));
  }
}

// Two backgrounds run dry after a few stages; with the supply the same
// training goes on for more stages (its first stages the same bytes), asks
// for the rounds in order, and a run resumed after a stage trained on a
// round's backgrounds asks for them again and ends with the same cascade.
TEST(MoreNegatives, RoundsLetADenseTrainingThatRanOutGoOn) {
  const CascadeParams p = smallParams(NegSampling::Dense);
  const std::vector<cv::Mat> two(backgrounds().begin(), backgrounds().begin() + 2);
  TrainOptions o;
  o.numStages = 12;
  TrainResult dry = trainCascade(positives(), two, p, o);
  std::printf("without: %zu stages, %s\n", dry.stages.size(), dry.message.c_str());
  ASSERT_EQ(dry.reason, StopReason::OutOfNegatives) << dry.message;
  const std::size_t k = dry.stages.size();

  Supply supply;
  TrainResult fed = trainCascade(positives(), two, p, o, {}, withSupply(supply));
  std::printf("with: %zu stages, %zu rounds, %s\n", fed.stages.size(), fed.rounds.size(),
              fed.message.c_str());
  for (const BackgroundRound& r : fed.rounds)
    std::printf("  round %d stage %d: +%d images, negatives %d -> %d, ratio %g -> %g\n", r.round,
                r.stage, r.images, r.negativesBefore, r.negativesAfter, r.ratioBefore,
                r.ratioAfter);
  ASSERT_GT(fed.stages.size(), k + 1);
  ASSERT_FALSE(fed.rounds.empty());
  EXPECT_EQ(fed.rounds[0].round, 1);
  EXPECT_EQ(fed.rounds[0].stage, static_cast<int>(k));
  EXPECT_EQ(fed.rounds[0].images, 2);
  EXPECT_LT(fed.rounds[0].negativesBefore, p.projmark.numNeg);
  for (const BackgroundRound& r : fed.rounds) {
    EXPECT_GT(r.scannedAfter, r.scannedBefore);
    EXPECT_GE(r.acceptedAfter, r.acceptedBefore);
    EXPECT_GE(r.negativesAfter, r.negativesBefore);
  }
  EXPECT_EQ(fed.backgrounds, 2 + 2 * static_cast<int>(fed.rounds.size()));
  std::vector<int> inOrder;
  for (int i = 1; i <= static_cast<int>(supply.asked.size()); ++i) inOrder.push_back(i);
  EXPECT_EQ(supply.asked, inOrder);
  // Until the first round the two trainings are the same.
  EXPECT_EQ(cascadeXml({p, std::vector<Stage>(fed.stages.begin(), fed.stages.begin() + k)}),
            xml(p, dry));

  // Resume after stage k + 1, which was trained on round 1's backgrounds.
  Supply again;
  TrainResult resumed = trainCascade(
      positives(), two, p, o, std::vector<Stage>(fed.stages.begin(), fed.stages.begin() + k + 1),
      withSupply(again));
  EXPECT_EQ(xml(p, resumed), xml(p, fed));
  EXPECT_EQ(resumed.rounds.size(), fed.rounds.size());
}

// The traincascade stream on a background smaller than the window (the
// reader skips it) is exhausted before stage 0 has one negative; rounds make
// it train, and a resumed run replays the stream with the rounds to the same
// cascade.
TEST(MoreNegatives, RoundsFeedTheTraincascadeStreamAndItsResume) {
  const CascadeParams p = smallParams(NegSampling::Traincascade);
  const std::vector<cv::Mat> flat = {cv::Mat(12, 12, CV_8UC1, cv::Scalar(90))};
  TrainOptions o;
  o.numStages = 12;
  o.maxNewStages = 3;
  TrainResult dry = trainCascade(positives(), flat, p, o);
  EXPECT_EQ(dry.reason, StopReason::OutOfNegatives) << dry.message;
  EXPECT_TRUE(dry.stages.empty());

  Supply supply;
  TrainResult fed = trainCascade(positives(), flat, p, o, {}, withSupply(supply));
  std::printf("with: %zu stages, %zu rounds, %s\n", fed.stages.size(), fed.rounds.size(),
              fed.message.c_str());
  ASSERT_EQ(fed.stages.size(), 3u) << fed.message;
  ASSERT_FALSE(fed.rounds.empty());
  EXPECT_EQ(fed.rounds[0].stage, 0);
  EXPECT_EQ(fed.rounds[0].negativesBefore, 0);
  EXPECT_EQ(fed.rounds[0].scannedBefore, 0u);

  Supply again;
  o.maxNewStages = 1;
  TrainResult resumed = trainCascade(positives(), flat, p, o,
                                     std::vector<Stage>(fed.stages.begin(), fed.stages.begin() + 2),
                                     withSupply(again));
  EXPECT_EQ(xml(p, resumed), xml(p, fed));
  EXPECT_FALSE(again.asked.empty());
}

// A supply that ends (returns no images) is not asked again, and training
// then stops by the usual rules.
TEST(MoreNegatives, AnEmptyRoundEndsTheRounds) {
  const CascadeParams p = smallParams(NegSampling::Dense);
  const std::vector<cv::Mat> two(backgrounds().begin(), backgrounds().begin() + 2);
  TrainOptions o;
  o.numStages = 12;
  Supply supply;
  supply.rounds = 1;
  TrainResult r = trainCascade(positives(), two, p, o, {}, withSupply(supply));
  EXPECT_EQ(r.rounds.size(), 1u);
  EXPECT_EQ(supply.asked, (std::vector<int>{1, 2}));
  EXPECT_NE(r.reason, StopReason::Completed);
  EXPECT_NE(r.message.find("with 1 rounds of more backgrounds"), std::string::npos) << r.message;
}

}  // namespace
}  // namespace projmark::trainer
