// Matching region proposals to labeled markers in one image (pure functions).
//
// Containment rule (default; paper Sect. 3.4). Parameters:
//   name                type    unit   default  meaning
//   tolerance_px        double  px     1        slack per side for "contains"
//   tolerance_fraction  double  -      0.05     slack per side as a fraction of
//                                               the marker's shorter box side
// The slack per side is t = max(tolerance_px, tolerance_fraction * min(w, h))
// of the marker box. Why: labeled boxes are pixel-rounded from the render and
// detectMultiScale windows come on a coarse grid of scales and positions, so a
// window that visually frames a marker can cut its outermost pixel row.
//   - marker M is complete in proposal P: M's box lies inside P grown by t;
//   - M is partly in P: not complete, but M's box shrunk by t overlaps P
//     (a touch within the rounding slack is not a partial marker).
// A proposal is
//   - a candidate for M if exactly one scored marker M is complete in it and
//     no other scored marker is complete or partly in it;
//   - TP if it is the first candidate for M in the matching order, a
//     "duplicate" FP if M was already matched;
//   - FP "several" if two or more scored markers are complete in it, FP
//     "partial" if some scored marker is only partly in it (and fewer than two
//     are complete), FP "background" if it touches no marker at all;
//   - ignored if it touches no scored marker but an excluded one.
// Excluded markers (attributes.exposure = "excluded", or iscrowd) are "don't
// care" regions: they never make a proposal false and are never FN.
// A scored marker no proposal matched is FN.
//
// IoU rule (--match iou): a proposal is TP for the unmatched scored marker of
// highest IoU >= threshold (ties: lower marker index); otherwise "duplicate"
// if its IoU with an already matched marker is >= threshold, ignored if its
// IoU with an excluded marker is >= threshold, "partial" if it overlaps a
// scored marker below the threshold, else "background". For a crowd region
// (iscrowd 1) the overlap is, as in COCO's evaluation, the intersection over
// the proposal's area: any proposal mostly inside a crowd is ignored, however
// many there are and however large the crowd.
//
// Matching order (both rules): score descending, then smaller proposal area,
// then y, x, and input index — deterministic, and among duplicate proposals
// the most confident, tightest one is the TP.
#pragma once

#include <limits>

#include <cstdint>
#include <variant>
#include <vector>

#include "core/box.h"
#include "core/coco.h"
#include "core/enum_names.h"

namespace projmark {

struct TruthMarker {
  Box box;
  ExposureClass exposure = ExposureClass::Normal;
  bool crowd = false;  // iscrowd 1 (then also excluded)
  // The grey-level std of its detector window (eval/window_contrast.h);
  // NaN when not measured (no images, or not a Haar cascade).
  double windowStd = std::numeric_limits<double>::quiet_NaN();
  bool excluded() const { return exposure == ExposureClass::Excluded; }
};

struct ContainmentRule {
  double tolerancePx = 1.0;
  double toleranceFraction = 0.05;
};

struct IouRule {
  double threshold = 0.5;
};

using MatchRule = std::variant<ContainmentRule, IouRule>;

enum class ProposalOutcome {
  TruePositive,
  Duplicate,   // FP: its marker was matched by an earlier proposal
  Several,     // FP: two or more complete markers
  Partial,     // FP: part of a marker
  Background,  // FP: no marker
  Ignored,     // on an excluded marker only
};

inline constexpr EnumNames<ProposalOutcome, 6> kProposalOutcomeNames{
    "proposal outcome",
    {{{ProposalOutcome::TruePositive, "tp"},
      {ProposalOutcome::Duplicate, "duplicate"},
      {ProposalOutcome::Several, "several"},
      {ProposalOutcome::Partial, "partial"},
      {ProposalOutcome::Background, "background"},
      {ProposalOutcome::Ignored, "ignored"}}}};
inline std::string_view outcomeName(ProposalOutcome o) {
  return kProposalOutcomeNames.name(o);
}
inline bool isFalsePositive(ProposalOutcome o) {
  return o != ProposalOutcome::TruePositive && o != ProposalOutcome::Ignored;
}

struct ProposalResult {
  ProposalOutcome outcome = ProposalOutcome::Background;
  int marker = -1;  // the matched (TP) or duplicated marker index, else -1
};

struct MatchResult {
  std::vector<ProposalResult> proposals;  // parallel to the input proposals
  std::vector<int> markerMatchedBy;       // per truth marker: proposal index or -1
  std::int64_t tp = 0, fp = 0, fn = 0, ignored = 0;
};

MatchResult matchImage(const std::vector<TruthMarker>& truth,
                       const std::vector<Detection>& proposals, const MatchRule& rule);

}  // namespace projmark
