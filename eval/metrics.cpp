#include "eval/metrics.h"

#include <algorithm>
#include <cmath>
#include <iterator>
#include <limits>
#include <set>

namespace projmark {

std::optional<double> Counts::recall() const {
  if (tp + fn == 0) return std::nullopt;
  return static_cast<double>(tp) / static_cast<double>(tp + fn);
}

std::optional<double> Counts::precision() const {
  if (tp + fp == 0) return std::nullopt;
  return static_cast<double>(tp) / static_cast<double>(tp + fp);
}

std::optional<double> Counts::f1() const {
  // 2 TP / (2 TP + FP + FN) equals 2 r p / (r + p) and stays defined when
  // one of them is.
  if (2 * tp + fp + fn == 0) return std::nullopt;
  return 2.0 * static_cast<double>(tp) / static_cast<double>(2 * tp + fp + fn);
}

Counts& Counts::operator+=(const Counts& o) {
  tp += o.tp;
  fp += o.fp;
  fn += o.fn;
  ignored += o.ignored;
  return *this;
}

std::vector<ImageEvaluation> matchDataset(const CocoDataset& truth,
                                          const std::vector<Detection>& detections,
                                          const MatchRule& rule) {
  std::map<std::int64_t, std::vector<Detection>> byImage;
  for (const Detection& d : detections) byImage[d.imageId].push_back(d);

  std::vector<ImageEvaluation> out;
  out.reserve(truth.images.size());
  for (const CocoImage& image : truth.images) {
    ImageEvaluation ev;
    ev.image = &image;
    ev.annotations = truth.annotationsOf(image.id);
    for (const CocoAnnotation* a : ev.annotations)
      ev.truth.push_back({a->bbox, a->exposure, a->crowd});
    auto it = byImage.find(image.id);
    if (it != byImage.end()) ev.proposals = it->second;

    std::set<std::int64_t> categories;
    for (const CocoAnnotation* a : ev.annotations) categories.insert(a->categoryId);
    for (const Detection& d : ev.proposals) categories.insert(d.categoryId);
    ev.match.proposals.resize(ev.proposals.size());
    ev.match.markerMatchedBy.assign(ev.truth.size(), -1);
    for (std::int64_t cat : categories) {
      std::vector<int> truthIdx, propIdx;
      std::vector<TruthMarker> t;
      std::vector<Detection> p;
      for (std::size_t m = 0; m < ev.truth.size(); ++m)
        if (ev.annotations[m]->categoryId == cat) truthIdx.push_back(m), t.push_back(ev.truth[m]);
      for (std::size_t i = 0; i < ev.proposals.size(); ++i)
        if (ev.proposals[i].categoryId == cat) propIdx.push_back(i), p.push_back(ev.proposals[i]);
      MatchResult r = matchImage(t, p, rule);
      for (std::size_t i = 0; i < p.size(); ++i) {
        ProposalResult pr = r.proposals[i];
        if (pr.marker >= 0) pr.marker = truthIdx[pr.marker];
        ev.match.proposals[propIdx[i]] = pr;
      }
      for (std::size_t m = 0; m < t.size(); ++m)
        ev.match.markerMatchedBy[truthIdx[m]] =
            r.markerMatchedBy[m] >= 0 ? propIdx[r.markerMatchedBy[m]] : -1;
      ev.match.tp += r.tp;
      ev.match.fp += r.fp;
      ev.match.fn += r.fn;
      ev.match.ignored += r.ignored;
    }
    out.push_back(std::move(ev));
  }
  return out;
}

namespace {

// "12-16" for a bin with both edges, "128+" for an open last bin.
std::string binLabel(double lo, double hi) {
  auto n = [](double v) { return std::to_string(static_cast<long long>(v)); };
  return std::isfinite(hi) ? n(lo) + "-" + n(hi) : n(lo) + "+";
}

// The rows {edge[i], edge[i + 1] (+inf for the last), counts[i]} of the bins
// that hold a marker.
template <class Row, std::size_t N>
std::vector<Row> nonEmptyBins(const double (&edges)[N], const std::vector<Counts>& counts) {
  std::vector<Row> rows;
  for (std::size_t i = 0; i < N; ++i)
    if (counts[i].tp + counts[i].fn > 0)
      rows.push_back({edges[i], i + 1 < N ? edges[i + 1] : std::numeric_limits<double>::infinity(),
                      counts[i]});
  return rows;
}

}  // namespace

std::string markerSizeLabel(const SizeRow& r) {
  return binLabel(r.minPx, r.maxPx);
}

bool ContrastRow::gated() const {
  return maxStd <= kHaarVarianceGate;
}

std::string windowStdLabel(const ContrastRow& r) {
  return binLabel(r.minStd, r.maxStd);
}

Metrics accumulate(const std::vector<ImageEvaluation>& images) {
  Metrics m;
  for (ExposureClass c : kScoredExposureClasses) m.byExposure[c] = {};
  std::set<std::string> keys;
  for (const ImageEvaluation& ev : images) {
    for (const auto& [k, v] : ev.image->attributes) keys.insert(k);
    for (const auto& [k, v] : ev.image->topLevelAttributes) keys.insert(k);
  }
  std::map<std::string, std::map<AttributeValue, GroupRow>> groups;
  constexpr std::size_t nSizes = std::size(kMarkerSizeEdgesPx);
  std::vector<Counts> bySize(nSizes);
  constexpr std::size_t nContrasts = std::size(kWindowStdEdges);
  std::vector<Counts> byContrast(nContrasts);

  for (const ImageEvaluation& ev : images) {
    ++m.images;
    Counts c{ev.match.tp, ev.match.fp, ev.match.fn, ev.match.ignored};
    m.overall += c;
    for (const ProposalResult& pr : ev.match.proposals) {
      switch (pr.outcome) {
        case ProposalOutcome::Duplicate:
          ++m.falsePositives.duplicate;
          break;
        case ProposalOutcome::Several:
          ++m.falsePositives.several;
          break;
        case ProposalOutcome::Partial:
          ++m.falsePositives.partial;
          break;
        case ProposalOutcome::Background:
          ++m.falsePositives.background;
          break;
        default:
          break;
      }
    }
    for (std::size_t k = 0; k < ev.truth.size(); ++k) {
      ExposureClass e = ev.truth[k].exposure;
      if (e == ExposureClass::Excluded) {
        ++m.excludedMarkers;
        continue;
      }
      // >= 0, so the bin index is too (the first edge is 0).
      const double side = std::max({0.0, ev.truth[k].box.w, ev.truth[k].box.h});
      const std::size_t bin = static_cast<std::size_t>(
          std::upper_bound(std::begin(kMarkerSizeEdgesPx), std::end(kMarkerSizeEdgesPx), side) -
          std::begin(kMarkerSizeEdgesPx) - 1);
      const bool found = ev.match.markerMatchedBy[k] >= 0;
      ++(found ? m.byExposure[e].tp : m.byExposure[e].fn);
      ++(found ? bySize[bin].tp : bySize[bin].fn);
      if (const double sd = ev.truth[k].windowStd; std::isfinite(sd)) {
        // (edge[i], edge[i + 1]]; [0, edge[1]] for the first bin.
        std::size_t c = 0;
        while (c + 1 < nContrasts && sd > kWindowStdEdges[c + 1]) ++c;
        ++(found ? byContrast[c].tp : byContrast[c].fn);
      }
    }
    for (const std::string& key : keys) {
      const AttributeValue* a = ev.image->attribute(key);
      AttributeValue v = a ? *a : AttributeValue(std::string(kMissingAttribute));
      GroupRow& row = groups[key][v];
      row.value = v;
      ++row.images;
      row.counts += c;
    }
  }
  m.byMarkerSize = nonEmptyBins<SizeRow>(kMarkerSizeEdgesPx, bySize);
  m.byWindowContrast = nonEmptyBins<ContrastRow>(kWindowStdEdges, byContrast);
  for (auto& [key, rows] : groups) {
    AttributeBreakdown b{key, {}};
    for (auto& [v, row] : rows) b.rows.push_back(row);
    // Images without the attribute go last, after the real values.
    std::stable_partition(b.rows.begin(), b.rows.end(), [](const GroupRow& r) {
      return r.value.number() || r.value.text() != kMissingAttribute;
    });
    m.byAttribute.push_back(std::move(b));
  }
  return m;
}

}  // namespace projmark
