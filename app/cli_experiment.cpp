// `projmark experiment SPEC.json -o DIR [--threads T] [--seed S] [--dry-run]`:
// the paper's experiment grid end to end (eval/experiment.h, docs/experiment.md).
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>

#include "core/cli.h"
#include "core/error.h"
#include "eval/experiment.h"
#include "eval/refinement.h"

namespace projmark {

namespace {

// The refinement mode's steps depend on earlier results (a kept candidate
// changes the next one), so a dry run can only list the fixed steps.
int runRefinementCommand(const RefinementSpec& spec, const ExperimentRunOptions& opt, bool dryRun) {
  if (dryRun) {
    std::size_t variants = 0;
    for (const auto& f : spec.factors) variants += f.values.size();
    std::printf(
        "refinement '%s' (%s, %s): base + up to %zu candidates over %zu factors, each a train "
        "and an eval step on the validation set; the candidates depend on earlier results\n",
        spec.name.c_str(), spec.marker.c_str(), spec.preset.c_str(), variants, spec.factors.size());
    return kExitOk;
  }
  const auto t0 = std::chrono::steady_clock::now();
  const RefinementResult result =
      runRefinement(spec, opt, [](const std::string& step, const std::string& state) {
        std::printf("%s: %s\n", step.c_str(), state.c_str());
        std::fflush(stdout);
      });
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const std::string table = writeRefinementReport(spec, opt, result, wall);
  std::size_t skipped = 0;
  for (const auto& o : result.steps) skipped += o.skipped;
  std::cout << "\n" << table;
  std::printf("%zu steps (%zu skipped as complete) in %.1f s; final row %zu; report: %s\n",
              result.steps.size(), skipped, wall, result.finalRow,
              (opt.outDir / "report.md").c_str());
  return kExitOk;
}

}  // namespace

int runExperimentCommand(int argc, char** argv) {
  CLI::App app(
      "Run an experiment grid end to end: generate training sets, train a cascade per marker "
      "kind x preset, generate test sets, evaluate every model on its test sets, write the "
      "paper's Tables 3/5 beside ours, plots and DIR/report.md. Completed steps are skipped.",
      argv[0]);
  std::string specFile, outDir;
  ExperimentRunOptions opt;
  bool dryRun = false;
  app.add_option("spec", specFile, "experiment spec JSON (scenes/experiments/*.json)")->required();
  app.add_option("-o,--output", outDir, "output directory")->required();
  app.add_option("--seed", opt.seed, "seed passed to every generate and train step")
      ->capture_default_str();
  app.add_option("--threads", opt.threads, "threads per step, 0 = all cores")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.add_flag("--dry-run", dryRun, "print the steps, their commands and state; write nothing");
  if (auto rc = parseCommandLine(app, argc, argv)) return *rc;

  if (!std::filesystem::exists(specFile))
    throw InputError(specFile + ": experiment spec does not exist");
  const JsonDocument doc = JsonDocument::load(specFile);
  opt.outDir = std::filesystem::absolute(outDir);
  if (isRefinementSpec(doc)) return runRefinementCommand(parseRefinementSpec(doc), opt, dryRun);
  const ExperimentSpec spec = parseExperimentSpec(doc);
  if (dryRun) {
    const auto steps = planExperiment(spec, opt);
    std::size_t done = 0;
    for (std::size_t i = 0; i < steps.size(); ++i) {
      const bool complete = stepComplete(steps[i], opt);
      done += complete;
      std::printf("[%zu/%zu] %-44s %s\n    projmark", i + 1, steps.size(), steps[i].id.c_str(),
                  complete ? "complete" : "to run");
      for (const auto& a : steps[i].args) std::printf(" %s", a.c_str());
      std::printf("\n");
    }
    std::printf("%zu steps, %zu complete, %zu to run\n", steps.size(), done, steps.size() - done);
    return kExitOk;
  }
  const auto t0 = std::chrono::steady_clock::now();
  const auto steps = planExperiment(spec, opt);
  auto outcomes = runExperiment(
      spec, opt,
      [](std::size_t i, std::size_t n, const ExperimentStep& s, const std::string& state) {
        std::printf("[%zu/%zu] %s: %s\n", i + 1, n, s.id.c_str(), state.c_str());
        std::fflush(stdout);
      });
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const std::string tables = writeExperimentReport(spec, opt, steps, outcomes, wall);
  std::size_t skipped = 0;
  for (const auto& o : outcomes) skipped += o.skipped;
  std::cout << "\n" << tables;
  std::printf("%zu steps (%zu skipped as complete) in %.1f s; report: %s\n", outcomes.size(),
              skipped, wall, (opt.outDir / "report.md").c_str());
  return kExitOk;
}

}  // namespace projmark
