#include "farm/farm_jobs.h"

#include <nlohmann/json.hpp>

#include "core/atomic_file.h"
#include "core/json_reader.h"

namespace projmark {

const Submission* FarmJobs::lastShardSubmission(int i) const {
  const Submission* last = nullptr;
  for (const Submission& s : submissions)
    if (s.kind == SubmissionKind::Shards)
      for (int t : s.tasks)
        if (t == i) last = &s;
  return last;
}

std::vector<std::string> FarmJobs::mergeJobIds() const {
  std::vector<std::string> ids;
  for (const Submission& s : submissions)
    if (s.kind == SubmissionKind::Merge) ids.push_back(s.jobId);
  return ids;
}

std::vector<std::string> FarmJobs::jobIds() const {
  std::vector<std::string> ids;
  for (const Submission& s : submissions) ids.push_back(s.jobId);
  return ids;
}

std::filesystem::path farmDirectory(const std::filesystem::path& datasetDir) {
  return datasetDir / "farm";
}

std::filesystem::path farmJobsPath(const std::filesystem::path& datasetDir) {
  return farmDirectory(datasetDir) / "jobs.json";
}

std::string farmJobsToJson(const FarmJobs& jobs) {
  nlohmann::ordered_json j;
  j["format"] = kFarmJobsFormat;
  j["spec"] = jobs.spec.string();
  j["output"] = jobs.output.string();
  j["projmark"] = jobs.projmark.string();
  j["shards"] = jobs.shards;
  j["seed"] = jobs.seed ? nlohmann::ordered_json(*jobs.seed) : nlohmann::ordered_json(nullptr);
  j["partition"] = jobs.partition;
  j["time"] = jobs.time;
  j["mem"] = jobs.mem;
  j["cpus"] = jobs.cpus;
  j["requeue"] = jobs.requeue;
  nlohmann::ordered_json subs = nlohmann::ordered_json::array();
  for (const Submission& s : jobs.submissions) {
    nlohmann::ordered_json e;
    e["kind"] = s.kind == SubmissionKind::Shards ? "shards" : "merge";
    e["job_id"] = s.jobId;
    if (s.kind == SubmissionKind::Shards)
      e["tasks"] = s.tasks;
    else
      e["after"] = s.after;
    e["script"] = s.script;
    subs.push_back(e);
  }
  j["submissions"] = subs;
  return j.dump(2) + "\n";
}

FarmJobs parseFarmJobs(std::string_view text, const std::string& name) {
  JsonDocument doc = JsonDocument::parse(text, name);
  JsonReader r = doc.root();
  if (!r.isObject()) r.fail("expected an object");
  if (r.string("format") != kFarmJobsFormat)
    r.failAt("format", std::string("expected \"") + kFarmJobsFormat + "\"");
  FarmJobs jobs;
  jobs.spec = r.string("spec");
  jobs.output = r.string("output");
  jobs.projmark = r.string("projmark");
  jobs.shards = static_cast<int>(r.integer("shards", {.min = 1, .max = 1000000}));
  if (auto seed = r.optionalMember("seed"); seed && !seed->json().is_null())
    jobs.seed = static_cast<std::uint64_t>(r.integer("seed", {.min = 0, .max = std::nullopt}));
  jobs.partition = r.string("partition", "");
  jobs.time = r.string("time", "");
  jobs.mem = r.string("mem", "");
  jobs.cpus = static_cast<int>(r.integer("cpus", 1, {.min = 1, .max = 4096}));
  jobs.requeue = r.boolean("requeue", false);
  if (auto subs = r.optionalArray("submissions")) {
    for (std::size_t i = 0; i < subs->size(); ++i) {
      JsonReader e = (*subs)[i];
      if (!e.isObject()) e.fail("expected an object");
      Submission s;
      s.kind = e.choice("kind", {"shards", "merge"}) == "shards" ? SubmissionKind::Shards
                                                                 : SubmissionKind::Merge;
      s.jobId = e.string("job_id");
      if (s.kind == SubmissionKind::Shards) {
        JsonReader tasks = e.array("tasks");
        for (std::size_t k = 0; k < tasks.size(); ++k) {
          double t = tasks[k].asNumber({.min = 0, .max = jobs.shards - 1.0});
          if (t != static_cast<int>(t)) tasks[k].fail("expected an integer shard index");
          s.tasks.push_back(static_cast<int>(t));
        }
      } else {
        JsonReader after = e.array("after");
        for (std::size_t k = 0; k < after.size(); ++k) s.after.push_back(after[k].asString());
      }
      s.script = e.string("script");
      e.finish();
      jobs.submissions.push_back(s);
    }
  }
  r.finish();
  return jobs;
}

FarmJobs loadFarmJobs(const std::filesystem::path& file) {
  return parseFarmJobs(readFile(file), file.string());
}

void saveFarmJobs(const std::filesystem::path& file, const FarmJobs& jobs) {
  writeFileAtomic(file, farmJobsToJson(jobs));
}

}  // namespace projmark
