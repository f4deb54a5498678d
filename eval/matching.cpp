#include "eval/matching.h"

#include <algorithm>
#include <numeric>

namespace projmark {

namespace {

std::vector<std::size_t> matchingOrder(const std::vector<Detection>& p) {
  std::vector<std::size_t> order(p.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    const Detection &da = p[a], &db = p[b];
    if (da.score != db.score) return da.score > db.score;
    if (da.bbox.area() != db.bbox.area()) return da.bbox.area() < db.bbox.area();
    if (da.bbox.y != db.bbox.y) return da.bbox.y < db.bbox.y;
    if (da.bbox.x != db.bbox.x) return da.bbox.x < db.bbox.x;
    return a < b;
  });
  return order;
}

// Classifies one proposal by what it holds, before deduplication.
ProposalResult classifyContainment(const std::vector<TruthMarker>& truth, const Box& p,
                                   const ContainmentRule& rule) {
  int complete = 0, partial = 0, onlyMarker = -1;
  bool touchesExcluded = false;
  for (std::size_t m = 0; m < truth.size(); ++m) {
    const Box& b = truth[m].box;
    double t = std::max(rule.tolerancePx, rule.toleranceFraction * std::min(b.w, b.h));
    bool isComplete = containsBox(p, b, t);
    bool isPartial = !isComplete && intersectionArea(p, inflate(b, -t)) > 0;
    if (truth[m].excluded()) {
      touchesExcluded = touchesExcluded || isComplete || isPartial;
      continue;
    }
    if (isComplete) {
      ++complete;
      onlyMarker = static_cast<int>(m);
    } else if (isPartial) {
      ++partial;
    }
  }
  if (complete >= 2) return {ProposalOutcome::Several, -1};
  if (partial > 0) return {ProposalOutcome::Partial, -1};
  if (complete == 1) return {ProposalOutcome::TruePositive, onlyMarker};
  if (touchesExcluded) return {ProposalOutcome::Ignored, -1};
  return {ProposalOutcome::Background, -1};
}

}  // namespace

MatchResult matchImage(const std::vector<TruthMarker>& truth,
                       const std::vector<Detection>& proposals, const MatchRule& rule) {
  MatchResult r;
  r.proposals.resize(proposals.size());
  r.markerMatchedBy.assign(truth.size(), -1);
  for (std::size_t i : matchingOrder(proposals)) {
    const Box& p = proposals[i].bbox;
    ProposalResult pr;
    if (const auto* c = std::get_if<ContainmentRule>(&rule)) {
      pr = classifyContainment(truth, p, *c);
      if (pr.outcome == ProposalOutcome::TruePositive && r.markerMatchedBy[pr.marker] >= 0)
        pr.outcome = ProposalOutcome::Duplicate;
    } else {
      const IouRule& iouRule = std::get<IouRule>(rule);
      double best = -1, bestMatched = -1, bestExcluded = 0;
      int bestMarker = -1, bestMatchedMarker = -1;
      for (std::size_t m = 0; m < truth.size(); ++m) {
        double v = iou(p, truth[m].box);
        if (truth[m].excluded()) {
          if (truth[m].crowd) v = p.area() > 0 ? intersectionArea(p, truth[m].box) / p.area() : 0;
          bestExcluded = std::max(bestExcluded, v);
        } else if (r.markerMatchedBy[m] < 0) {
          if (v > best) best = v, bestMarker = static_cast<int>(m);
        } else if (v > bestMatched) {
          bestMatched = v, bestMatchedMarker = static_cast<int>(m);
        }
      }
      if (bestMarker >= 0 && best >= iouRule.threshold)
        pr = {ProposalOutcome::TruePositive, bestMarker};
      else if (bestMatchedMarker >= 0 && bestMatched >= iouRule.threshold)
        pr = {ProposalOutcome::Duplicate, bestMatchedMarker};
      else if (bestExcluded >= iouRule.threshold)
        pr = {ProposalOutcome::Ignored, -1};
      else if (std::max(best, bestMatched) > 0)
        pr = {ProposalOutcome::Partial, -1};
      else
        pr = {ProposalOutcome::Background, -1};
    }
    if (pr.outcome == ProposalOutcome::TruePositive)
      r.markerMatchedBy[pr.marker] = static_cast<int>(i);
    r.proposals[i] = pr;
  }
  for (const ProposalResult& pr : r.proposals) {
    if (pr.outcome == ProposalOutcome::TruePositive)
      ++r.tp;
    else if (pr.outcome == ProposalOutcome::Ignored)
      ++r.ignored;
    else
      ++r.fp;
  }
  for (std::size_t m = 0; m < truth.size(); ++m)
    if (!truth[m].excluded() && r.markerMatchedBy[m] < 0) ++r.fn;
  return r;
}

}  // namespace projmark
