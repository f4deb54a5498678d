// The aggregate files of a dataset, written from the item records in plan
// order once every item is complete, so a 1-shard and an N-shard run (and a
// resumed run) give the same bytes. Layout (docs/dataset-spec.md):
//
//   DIR/plan.json                 the plan: spec, seed, version, items
//   DIR/items/SET/NNNNNN.json     one record per item (files + labels)
//   DIR/train/pos/*.png           positive crops (sample_size)
//   DIR/train/neg/*.png           negative crops (sample_size)
//   DIR/train/info.dat            positives, one box per crop (the whole crop)
//   DIR/train/positives.vec       positives at vec_size (opencv_createsamples)
//   DIR/train/positives.json      COCO: tight marker box + exposure per crop
//   DIR/train/bg.txt              negatives
//   DIR/val/images/*.png, DIR/val/annotations.json, DIR/val/info.dat
//   DIR/test/images/*.png, DIR/test/annotations.json, DIR/test/info.dat
//   DIR/contact_sheet.png         random positives (top) and negatives
//   DIR/manifest.json             spec, seed, version, counts, SHA-256 of every file
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "core/coco.h"
#include "generator/dataset_spec.h"
#include "generator/work_plan.h"

namespace projmark {

// The plan file: everything the merge needs without the spec's part files.
nlohmann::json makePlanJson(const DatasetSpec& spec, std::uint64_t seed,
                            const std::vector<WorkItem>& plan);
std::vector<WorkItem> planFromJson(const nlohmann::json& planJson);

// Writes DIR/plan.json, or checks that an existing one is identical (a resumed
// run or another shard of the same dataset). Throws InputError if DIR holds a
// different dataset.
void writeOrCheckPlan(const std::filesystem::path& dir, const nlohmann::json& planJson);

struct MergeSummary {
  int positives = 0, negatives = 0, validationFrames = 0, testFrames = 0;
  int validationMarkers = 0, testMarkers = 0;
  int positivesShort = 0, negativesShort = 0;  // asked for but not produced
  int backgroundFrames = 0;                    // full negative frames in bg.txt
  int centredNegatives = 0;                    // negatives.centred_crops in bg.txt
  int userNegatives = 0;                       // the user's photographs in bg.txt
  int staleTemporariesRemoved = 0;             // left in the item folders by killed writers
  int surplusRewritten = 0;         // surplus items that ran, given the skipped form (work_plan.h)
  int surplusLeftoversRemoved = 0;  // files of surplus items that no record listed
};

// Items of the plan whose record is missing or fails its checksums.
std::vector<WorkItem> incompleteItems(const std::filesystem::path& dir,
                                      const std::vector<WorkItem>& plan);

// Reads DIR/plan.json and every record, then writes the aggregates and the
// manifest. Throws std::runtime_error listing incomplete items, if any.
// Once every item is complete it removes the temporary files
// (core/atomic_file.h) that item writers killed mid-write left in the item
// folders (train/pos, train/neg, val/images, test/images, items/*): no live
// item writer can own one then, since an item's record is written last. The
// merge's own outputs (train/, val/, test/, the top level) are not touched,
// where another merge of the same dataset may be writing. Surplus items that
// ran (work_plan.h) lose their files and get the record of a skipped one,
// so that the dataset is the same bytes whichever items a run skipped.
// Merges of one dataset take turns (an exclusive flock on the hidden
// DIR/.merge.lock), so that one merge's rewrites never look like an
// incomplete item to another merging at the same time.
MergeSummary mergeDataset(const std::filesystem::path& dir);

// Pieces, exposed for tests.
// The COCO set of frame records (set validation or test), written by
// core/coco.h's writer with integer geometry.
CocoDataset cocoFromRecords(const std::vector<nlohmann::json>& records,
                            const std::string& categoryName, const std::string& datasetName,
                            const std::string& setLabel);
// A grid of tiles (CV_8UC1, any sizes, letterboxed into `tile`).
cv::Mat contactSheet(const std::vector<cv::Mat>& tiles, cv::Size tile, int columns);
// Resizes a crop to the .vec size as opencv_createsamples does for -info
// input: INTER_AREA when shrinking both sides, INTER_LINEAR otherwise.
cv::Mat vecSample(const cv::Mat& crop, cv::Size vecSize);
// Encodes a CV_8UC1/CV_16UC1 image as PNG (fixed compression) and writes it
// atomically; returns its SHA-256.
std::string writePngAtomic(const std::filesystem::path& path, const cv::Mat& image);

}  // namespace projmark
