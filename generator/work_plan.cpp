#include "generator/work_plan.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/sha256.h"
#include "renderer/sensor.h"

namespace projmark {

int positiveFrameCount(const DatasetSpec& spec) {
  const PositiveSet& p = spec.positives;
  if (p.count <= 0) return 0;
  int frames = (p.count + p.markersPerFrame - 1) / p.markersPerFrame;
  return frames + static_cast<int>(std::ceil(p.spareFrames * frames));
}

int negativeTilesPerFrame(const DatasetSpec& spec) {
  SensorParams sp = sensorPreset(spec.negatives.sensor);
  int w = static_cast<int>(std::lround(sp.width * spec.negatives.resolutionScale));
  int h = static_cast<int>(std::lround(sp.height * spec.negatives.resolutionScale));
  return std::max(1, (w / spec.sampleSize.width) * (h / spec.sampleSize.height));
}

int negativeFrameCount(const DatasetSpec& spec) {
  const NegativeSet& n = spec.negatives;
  if (n.count <= 0) return 0;
  // Spare as a fraction of the tiles asked for, not of whole frames: with
  // 96 tiles a frame, 1000 tiles and 10 % spare need 12 frames, where a
  // fraction of the 11 frames rounded up to whole frames planned 14.
  const int tiles = negativeTilesPerFrame(spec);
  const double wanted = n.count * (1.0 + n.spareFrames);
  const int frames = static_cast<int>(std::ceil(wanted / tiles - 1e-9));
  return std::max(frames, n.fullFrames);
}

std::vector<WorkItem> buildPlan(const DatasetSpec& spec) {
  std::vector<WorkItem> plan;
  auto add = [&](WorkItem w) {
    w.ordinal = static_cast<int>(plan.size());
    plan.push_back(w);
  };
  for (int i = 0, n = positiveFrameCount(spec); i < n; ++i) add({SetKind::Positives, i});
  for (int i = 0, n = negativeFrameCount(spec); i < n; ++i) add({SetKind::Negatives, i});
  for (SetKind kind : {SetKind::Validation, SetKind::Test}) {
    const auto& sessions = kind == SetKind::Validation ? spec.validation : spec.test;
    int index = 0;
    for (std::size_t s = 0; s < sessions.size(); ++s)
      for (int pose = 0; pose < sessions[s].poses; ++pose)
        for (double e : sessions[s].exposureMs)
          for (double t : sessions[s].tiltDeg) {
            WorkItem w{kind, index++};
            w.session = static_cast<int>(s);
            w.pose = pose;
            w.exposureMs = e;
            w.tiltDeg = t;
            add(w);
          }
  }
  return plan;
}

Shard parseShard(const std::string& s) {
  int i = -1, n = -1;
  char extra = 0;
  if (std::sscanf(s.c_str(), "%d/%d%c", &i, &n, &extra) != 2 || n < 1 || i < 0 || i >= n)
    throw InputError("--shard: expected i/N with 0 <= i < N (e.g. 0/3), got \"" + s + "\"");
  return {i, n};
}

std::string frameStem(const WorkItem& item) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "%06d", item.index);
  return buf;
}

std::filesystem::path recordPath(const WorkItem& item) {
  return std::filesystem::path("items") / setName(item.set) / (frameStem(item) + ".json");
}

std::optional<nlohmann::json> readCompleteRecord(const std::filesystem::path& dir,
                                                 const WorkItem& item) {
  std::filesystem::path p = dir / recordPath(item);
  std::error_code ec;
  if (!std::filesystem::is_regular_file(p, ec)) return std::nullopt;
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(readFile(p));
  } catch (const std::exception&) {
    return std::nullopt;
  }
  if (!j.is_object() || j.value("set", "") != setName(item.set) ||
      j.value("index", -1) != item.index || !j.contains("files") || !j["files"].is_object())
    return std::nullopt;
  for (auto it = j["files"].begin(); it != j["files"].end(); ++it) {
    std::filesystem::path f = dir / it.key();
    if (!it.value().is_string() || !std::filesystem::is_regular_file(f, ec)) return std::nullopt;
    if (sha256File(f) != it.value().get<std::string>()) return std::nullopt;
  }
  return j;
}

int surplusQuota(const DatasetSpec& spec, SetKind set) {
  if (set == SetKind::Positives) return std::max(0, spec.positives.count);
  if (set == SetKind::Negatives) return std::max(0, spec.negatives.count);
  return 0;
}

int alwaysKept(const DatasetSpec& spec, SetKind set) {
  return set == SetKind::Negatives ? std::max(0, spec.negatives.fullFrames) : 0;
}

bool provesSurplus(int quota, int kept, const WorkItem& item, long cropsBefore) {
  return quota > 0 && item.index >= kept && cropsBefore >= quota;
}

nlohmann::json surplusRecord(const WorkItem& item) {
  return {{"set", setName(item.set)},
          {"index", item.index},
          {"files", nlohmann::json::object()},
          {item.set == SetKind::Negatives ? "negatives" : "positives", nlohmann::json::array()},
          {"surplus", true}};
}

bool isSurplusRecord(const nlohmann::json& record) {
  // A damaged field (not a boolean) does not make a record surplus.
  if (!record.is_object() || !record.contains("surplus")) return false;
  const nlohmann::json& s = record.at("surplus");
  return s.is_boolean() && s.get<bool>();
}

std::string dumpJson(const nlohmann::json& j) {
  return j.dump(2) + "\n";
}

}  // namespace projmark
