#include "eval/matching.h"

#include <algorithm>

#include <gtest/gtest.h>

namespace projmark {
namespace {

Detection prop(double x, double y, double w, double h, double score = 1.0) {
  return {1, 1, {x, y, w, h}, score};
}

TruthMarker marker(double x, double y, double w, double h,
                   ExposureClass e = ExposureClass::Normal) {
  return {{x, y, w, h}, e};
}

void expectCounts(const MatchResult& r, int tp, int fp, int fn, int ignored = 0) {
  EXPECT_EQ(r.tp, tp);
  EXPECT_EQ(r.fp, fp);
  EXPECT_EQ(r.fn, fn);
  EXPECT_EQ(r.ignored, ignored);
}

TEST(Matching, BoxAroundOneMarkerIsTruePositive) {
  MatchResult r = matchImage({marker(100, 100, 40, 40)}, {prop(80, 80, 80, 80)}, ContainmentRule{});
  expectCounts(r, 1, 0, 0);
  EXPECT_EQ(r.proposals[0].outcome, ProposalOutcome::TruePositive);
  EXPECT_EQ(r.proposals[0].marker, 0);
  EXPECT_EQ(r.markerMatchedBy[0], 0);
}

TEST(Matching, BoxAroundTwoMarkersIsFalsePositiveAndBothAreMissed) {
  MatchResult r = matchImage({marker(100, 100, 40, 40), marker(160, 100, 40, 40)},
                             {prop(90, 90, 120, 60)}, ContainmentRule{});
  expectCounts(r, 0, 1, 2);
  EXPECT_EQ(r.proposals[0].outcome, ProposalOutcome::Several);
}

TEST(Matching, BoxAroundHalfAMarkerIsFalsePositive) {
  MatchResult r = matchImage({marker(100, 100, 40, 40)}, {prop(80, 80, 40, 80)}, ContainmentRule{});
  expectCounts(r, 0, 1, 1);
  EXPECT_EQ(r.proposals[0].outcome, ProposalOutcome::Partial);
}

TEST(Matching, OneCompleteMarkerPlusPartOfAnotherIsFalsePositive) {
  // Contains A completely and cuts B in half.
  MatchResult r = matchImage({marker(100, 100, 40, 40), marker(150, 100, 40, 40)},
                             {prop(90, 90, 80, 60)}, ContainmentRule{});
  expectCounts(r, 0, 1, 2);
  EXPECT_EQ(r.proposals[0].outcome, ProposalOutcome::Partial);
}

TEST(Matching, DuplicateProposalIsFalsePositiveAndTheMoreConfidentOneWins) {
  std::vector<Detection> p = {prop(85, 85, 70, 70, 3.0), prop(80, 80, 80, 80, 5.0)};
  MatchResult r = matchImage({marker(100, 100, 40, 40)}, p, ContainmentRule{});
  expectCounts(r, 1, 1, 0);
  EXPECT_EQ(r.proposals[1].outcome, ProposalOutcome::TruePositive);
  EXPECT_EQ(r.proposals[0].outcome, ProposalOutcome::Duplicate);
  EXPECT_EQ(r.proposals[0].marker, 0);
}

TEST(Matching, EqualScoresTheTighterProposalWins) {
  std::vector<Detection> p = {prop(60, 60, 120, 120), prop(90, 90, 60, 60)};
  MatchResult r = matchImage({marker(100, 100, 40, 40)}, p, ContainmentRule{});
  expectCounts(r, 1, 1, 0);
  EXPECT_EQ(r.proposals[1].outcome, ProposalOutcome::TruePositive);
  EXPECT_EQ(r.proposals[0].outcome, ProposalOutcome::Duplicate);
}

TEST(Matching, ExcludedMarkerCountsNeitherWay) {
  std::vector<TruthMarker> t = {marker(100, 100, 40, 40, ExposureClass::Excluded)};
  // A proposal on it is ignored, half of it too; no proposal: not a FN.
  expectCounts(matchImage(t, {prop(80, 80, 80, 80)}, ContainmentRule{}), 0, 0, 0, 1);
  expectCounts(matchImage(t, {prop(80, 80, 40, 80)}, ContainmentRule{}), 0, 0, 0, 1);
  expectCounts(matchImage(t, {}, ContainmentRule{}), 0, 0, 0, 0);
  // An excluded neighbour does not spoil a proposal around a scored marker.
  t.push_back(marker(160, 100, 40, 40));
  MatchResult r = matchImage(t, {prop(90, 90, 120, 60)}, ContainmentRule{});
  expectCounts(r, 1, 0, 0, 0);
  EXPECT_EQ(r.proposals[0].marker, 1);
}

TEST(Matching, MissedMarkersAreFalseNegativesAndBackgroundIsFalsePositive) {
  std::vector<TruthMarker> t = {marker(100, 100, 40, 40), marker(300, 100, 40, 40)};
  expectCounts(matchImage(t, {}, ContainmentRule{}), 0, 0, 2);
  MatchResult r = matchImage(t, {prop(500, 500, 50, 50)}, ContainmentRule{});
  expectCounts(r, 0, 1, 2);
  EXPECT_EQ(r.proposals[0].outcome, ProposalOutcome::Background);
}

TEST(Matching, ToleranceCoversBoxRoundingButNotACutMarker) {
  // Marker 40 px: slack = max(1, 0.05 * 40) = 2 px per side.
  std::vector<TruthMarker> t = {marker(100, 100, 40, 40)};
  expectCounts(matchImage(t, {prop(102, 100, 60, 60)}, ContainmentRule{}), 1, 0, 0);  // 2 px cut
  expectCounts(matchImage(t, {prop(103, 100, 60, 60)}, ContainmentRule{}), 0, 1, 1);  // 3 px cut
  expectCounts(matchImage(t, {prop(103, 100, 60, 60)}, ContainmentRule{3.0, 0.0}), 1, 0, 0);
  // Touching a neighbour within the slack does not make the proposal partial.
  t.push_back(marker(150, 100, 40, 40));
  expectCounts(matchImage(t, {prop(95, 95, 57, 50)}, ContainmentRule{}), 1, 0, 1);
  expectCounts(matchImage(t, {prop(95, 95, 60, 50)}, ContainmentRule{}), 0, 1, 2);
}

TEST(Matching, IouRule) {
  std::vector<TruthMarker> t = {marker(100, 100, 40, 40)};
  expectCounts(matchImage(t, {prop(100, 100, 40, 40)}, IouRule{0.5}), 1, 0, 0);
  // IoU of a box twice as wide: 0.5 -> TP at 0.5, partial FP at 0.6.
  expectCounts(matchImage(t, {prop(100, 100, 80, 40)}, IouRule{0.5}), 1, 0, 0);
  MatchResult r = matchImage(t, {prop(100, 100, 80, 40)}, IouRule{0.6});
  expectCounts(r, 0, 1, 1);
  EXPECT_EQ(r.proposals[0].outcome, ProposalOutcome::Partial);
  // The paper's rule accepts a loose 2:1 window that IoU rejects.
  expectCounts(matchImage(t, {prop(80, 80, 80, 80)}, IouRule{0.5}), 0, 1, 1);
  // Duplicate.
  r = matchImage(t, {prop(100, 100, 40, 40, 2), prop(101, 100, 40, 40, 1)}, IouRule{0.5});
  expectCounts(r, 1, 1, 0);
  EXPECT_EQ(r.proposals[1].outcome, ProposalOutcome::Duplicate);
}

TEST(Matching, ResultDoesNotDependOnProposalOrder) {
  std::vector<TruthMarker> t = {marker(100, 100, 40, 40), marker(200, 100, 40, 40),
                                marker(300, 100, 40, 40, ExposureClass::Excluded)};
  std::vector<Detection> p = {prop(90, 90, 60, 60, 2),  prop(85, 85, 70, 70, 2),
                              prop(190, 90, 60, 60, 1), prop(295, 95, 50, 50, 4),
                              prop(90, 90, 160, 60, 3), prop(600, 600, 30, 30, 9)};
  MatchResult ref = matchImage(t, p, ContainmentRule{});
  expectCounts(ref, 2, 3, 0, 1);
  std::vector<std::size_t> perm = {0, 1, 2, 3, 4, 5};
  while (std::next_permutation(perm.begin(), perm.end())) {
    std::vector<Detection> q;
    for (std::size_t i : perm) q.push_back(p[i]);
    MatchResult r = matchImage(t, q, ContainmentRule{});
    for (std::size_t k = 0; k < perm.size(); ++k)
      ASSERT_EQ(r.proposals[k].outcome, ref.proposals[perm[k]].outcome);
  }
}

}  // namespace
}  // namespace projmark

namespace projmark {
namespace {

// COCO's rule for iscrowd regions under IoU matching: the overlap is the
// intersection over the proposal's area (inside a 200x200 crowd, a 40x40
// proposal has IoU 1600 / 40000 = 0.04 but overlap 1).
TEST(Matching, IouRuleIgnoresProposalsInsideACrowdRegion) {
  TruthMarker crowd{{0, 0, 200, 200}, ExposureClass::Excluded, true};
  TruthMarker scored{{300, 0, 40, 40}};
  std::vector<Detection> p = {
      {1, 1, {20, 20, 40, 40}, 1.0},    // inside: 1600 / 1600 -> ignored
      {1, 1, {100, 100, 40, 40}, 1.0},  // inside as well: a crowd absorbs any number
      {1, 1, {180, 50, 40, 40}, 1.0},   // 20 x 40 inside: 800 / 1600 = 0.5 -> ignored
      {1, 1, {190, 50, 40, 40}, 1.0},   // 10 x 40 inside: 0.25 -> background
      {1, 1, {300, 0, 40, 40}, 1.0}};   // the scored marker -> TP
  MatchResult r = matchImage({crowd, scored}, p, IouRule{0.5});
  EXPECT_EQ(r.tp, 1);
  EXPECT_EQ(r.fp, 1);
  EXPECT_EQ(r.fn, 0);
  EXPECT_EQ(r.ignored, 3);
  EXPECT_EQ(r.proposals[3].outcome, ProposalOutcome::Background);
  // An excluded marker that is not a crowd keeps the plain IoU: 0.04 < 0.5.
  TruthMarker excluded{{0, 0, 200, 200}, ExposureClass::Excluded, false};
  r = matchImage({excluded, scored}, p, IouRule{0.5});
  EXPECT_EQ(r.ignored, 0);
  EXPECT_EQ(r.fp, 4);
  // The containment rule ignores what touches the region shrunk by its slack
  // (max(1, 0.05 x 200) = 10 px: x 10..190), so the proposal at x 190..230 is
  // background there too.
  r = matchImage({crowd, scored}, p, ContainmentRule{});
  EXPECT_EQ(r.ignored, 3);
  EXPECT_EQ(r.fp, 1);
  EXPECT_EQ(r.tp, 1);
}

}  // namespace
}  // namespace projmark
