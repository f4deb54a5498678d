#include "generator/dataset_writer.h"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <map>
#include <stdexcept>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/limits.h"
#include "core/rng.h"
#include "core/sha256.h"
#include "core/vec_file.h"
#include "generator/user_negatives.h"

#ifndef PROJMARK_VERSION
#define PROJMARK_VERSION "unknown"
#endif

namespace projmark {

namespace fs = std::filesystem;

namespace {

constexpr const char* kPlanFormat = "projmark-dataset-plan/1";

}  // namespace

std::string writePngAtomic(const fs::path& path, const cv::Mat& image) {
  std::vector<uchar> buf;
  // Fixed compression level: the bytes (and so the checksums) do not depend
  // on OpenCV's default.
  if (!cv::imencode(".png", image, buf, {cv::IMWRITE_PNG_COMPRESSION, 3}))
    throw std::runtime_error("cannot encode PNG " + path.string());
  std::string_view bytes(reinterpret_cast<const char*>(buf.data()), buf.size());
  writeFileAtomic(path, bytes);
  return sha256Hex(bytes);
}

nlohmann::json makePlanJson(const DatasetSpec& spec, std::uint64_t seed,
                            const std::vector<WorkItem>& plan) {
  nlohmann::json items = nlohmann::json::array();
  for (const WorkItem& w : plan)
    items.push_back({setName(w.set), w.index, w.session, w.pose, w.exposureMs, w.tiltDeg});
  nlohmann::json j = {
      {"format", kPlanFormat},
      {"projmark_version", PROJMARK_VERSION},
      {"name", spec.name},
      {"seed", seed},
      {"category", markerShapeName(spec.marker.shape)},
      {"preset", spec.effects.preset},
      {"counts", {{"positives", spec.positives.count}, {"negatives", spec.negatives.count}}},
      {"sample_size", {spec.sampleSize.width, spec.sampleSize.height}},
      {"vec_size", {spec.vecSize.width, spec.vecSize.height}},
      {"spec", spec.source},
      {"items", items}};
  // Only when asked for: plans without photos keep their bytes.
  if (!spec.negatives.photoDirs.empty() && spec.negatives.count > 0)
    j["user_negatives"] = userNegativesPlan(listUserPhotos(spec.negatives.photoDirs));
  return j;
}

std::vector<WorkItem> planFromJson(const nlohmann::json& j) {
  std::vector<WorkItem> plan;
  for (const auto& row : j.at("items")) {
    WorkItem w;
    w.set = kSetNames.parse(row.at(0).get<std::string>(), "plan.json",
                            "/items/" + std::to_string(plan.size()) + "/0");
    w.index = row.at(1).get<int>();
    w.session = row.at(2).get<int>();
    w.pose = row.at(3).get<int>();
    w.exposureMs = row.at(4).get<double>();
    w.tiltDeg = row.at(5).get<double>();
    w.ordinal = static_cast<int>(plan.size());
    plan.push_back(w);
  }
  return plan;
}

void writeOrCheckPlan(const fs::path& dir, const nlohmann::json& planJson) {
  fs::path p = dir / "plan.json";
  std::string text = dumpJson(planJson);
  std::error_code ec;
  if (fs::exists(p, ec)) {
    if (readFile(p) != text)
      throw InputError(p.string() +
                       ": the output directory holds a different dataset (spec, seed or projmark "
                       "version differ); use a new directory or remove it");
    return;
  }
  writeFileAtomic(p, text);
}

std::vector<WorkItem> incompleteItems(const fs::path& dir, const std::vector<WorkItem>& plan) {
  std::vector<WorkItem> out;
  for (const WorkItem& w : plan)
    if (!readCompleteRecord(dir, w)) out.push_back(w);
  return out;
}

namespace {

// A value of an item record that the generator wrote as a scalar.
AttributeValue scalarFromRecord(const nlohmann::json& j, const std::string& key) {
  auto v = AttributeValue::fromJson(j);
  if (!v)
    throw std::runtime_error("item record: \"" + key + "\" is not a number, a string or a boolean");
  return *v;
}

// Image attributes of an item record.
Attributes attributesFromRecord(const nlohmann::json& j) {
  Attributes out;
  for (const auto& item : j.items())
    out.emplace(item.key(), scalarFromRecord(item.value(), item.key()));
  return out;
}

CocoAnnotation annotationFromRecord(const nlohmann::json& a, std::int64_t id,
                                    std::int64_t imageId) {
  CocoAnnotation ann;
  ann.id = id;
  ann.imageId = imageId;
  ann.categoryId = 1;
  const auto& b = a.at("bbox");
  ann.bbox = {b.at(0).get<double>(), b.at(1).get<double>(), b.at(2).get<double>(),
              b.at(3).get<double>()};
  ann.area = ann.bbox.w * ann.bbox.h;
  ann.exposure = parseExposureClass(a.at("exposure").get<std::string>(), "item record", "exposure");
  // Only specs with a rotation_deg range carry it (older datasets keep their bytes).
  if (a.contains("rotation_deg"))
    ann.attributes.emplace("rotation_deg", scalarFromRecord(a.at("rotation_deg"), "rotation_deg"));
  return ann;
}

}  // namespace

CocoDataset cocoFromRecords(const std::vector<nlohmann::json>& records,
                            const std::string& categoryName, const std::string& datasetName,
                            const std::string& setLabel) {
  CocoDataset d;
  d.info = {datasetName + " " + setLabel + " set", PROJMARK_VERSION, "projmark generate"};
  d.categories = {{1, categoryName}};
  std::int64_t imageId = 0, annId = 0;
  for (const auto& r : records) {
    const auto& f = r.at("frame");
    CocoImage im;
    im.id = ++imageId;
    im.fileName = f.at("file_name").get<std::string>();
    im.width = f.at("width").get<int>();
    im.height = f.at("height").get<int>();
    im.attributes = attributesFromRecord(f.at("attributes"));
    d.images.push_back(std::move(im));
    for (const auto& a : f.at("annotations")) {
      CocoAnnotation ann = annotationFromRecord(a, ++annId, imageId);
      ann.attributes.emplace("marker_id", scalarFromRecord(a.at("marker_id"), "marker_id"));
      // Records with the true mask: COCO RLE segmentation, area = mask pixels.
      if (a.contains("segmentation")) {
        const auto& seg = a.at("segmentation");
        ann.rleCounts = seg.at("counts").get<std::vector<std::uint32_t>>();
        ann.rleSize = {seg.at("size").at(0).get<int>(), seg.at("size").at(1).get<int>()};
        ann.area = a.at("pixels").get<double>();
      }
      d.annotations.push_back(std::move(ann));
    }
  }
  d.reindex();
  return d;
}

cv::Mat contactSheet(const std::vector<cv::Mat>& tiles, cv::Size tile, int columns) {
  constexpr int kGap = 2;
  int n = static_cast<int>(tiles.size());
  int rows = std::max(1, (n + columns - 1) / columns);
  cv::Mat sheet(rows * (tile.height + kGap) + kGap, columns * (tile.width + kGap) + kGap, CV_8UC1,
                cv::Scalar(128));
  for (int i = 0; i < n; ++i) {
    cv::Mat t = tiles[i];
    if (t.depth() == CV_16U) t.convertTo(t, CV_8U, 1.0 / 257.0);
    cv::Mat fitted;
    cv::resize(t, fitted, tile, 0, 0, cv::INTER_AREA);
    int r = i / columns, c = i % columns;
    fitted.copyTo(sheet(cv::Rect(kGap + c * (tile.width + kGap), kGap + r * (tile.height + kGap),
                                 tile.width, tile.height)));
  }
  return sheet;
}

cv::Mat vecSample(const cv::Mat& crop, cv::Size vecSize) {
  cv::Mat out;
  bool shrink = crop.cols >= vecSize.width && crop.rows >= vecSize.height;
  cv::resize(crop, out, vecSize, 0, 0, shrink ? cv::INTER_AREA : cv::INTER_LINEAR);
  return out;
}

namespace {

cv::Mat readGrey8(const fs::path& p) {
  cv::Mat m = cv::imread(p.string(), cv::IMREAD_UNCHANGED);
  if (m.empty()) throw std::runtime_error("cannot read image " + p.string());
  if (m.channels() != 1) cv::cvtColor(m, m, cv::COLOR_BGR2GRAY);
  if (m.depth() == CV_16U) m.convertTo(m, CV_8U, 1.0 / 257.0);
  return m;
}

// Every file under dir (relative, generic form), except the manifest and
// temporary files, sorted.
std::vector<std::string> listFiles(const fs::path& dir) {
  std::vector<std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    if (!e.is_regular_file()) continue;
    std::string rel = e.path().lexically_relative(dir).generic_string();
    if (rel == "manifest.json" || e.path().filename().string().rfind(".", 0) == 0) continue;
    // DIR/farm/ holds `projmark farm`'s scripts, logs and job record, which
    // differ between a farm run and a single run: not part of the dataset.
    if (rel.rfind("farm/", 0) == 0) continue;
    out.push_back(rel);
  }
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace

namespace {

// mergeDataset(): the temporaries killed item writers left (see the header).
int removeStaleItemTemporaries(const fs::path& dir) {
  std::vector<fs::path> folders = {dir / "train/pos", dir / "train/neg", dir / "val/images",
                                   dir / "test/images"};
  std::error_code ec;
  if (fs::is_directory(dir / "items", ec))
    for (const auto& e : fs::directory_iterator(dir / "items"))
      if (e.is_directory()) folders.push_back(e.path());
  int removed = 0;
  for (const fs::path& folder : folders) {
    if (!fs::is_directory(folder, ec)) continue;
    std::vector<fs::path> stale;
    for (const auto& e : fs::directory_iterator(folder))
      if (e.is_regular_file() && isTemporaryPath(e.path())) stale.push_back(e.path());
    for (const fs::path& f : stale) removed += fs::remove(f, ec) ? 1 : 0;
  }
  return removed;
}

// Files of a surplus item that no record lists: a run killed after the item
// wrote its images and before its record, whose item the next run then
// skipped as surplus (GenerateCli.KilledRunResumesToTheSameBytes found them
// in the manifest). Named as writeItem (item_record.cpp) names an item's
// files: train/pos/pNNNNNN_*, train/neg/nNNNNNN_*, train/neg/cNNNNNN_* and
// train/neg/fNNNNNN.png.
int removeSurplusLeftovers(const fs::path& dir, const WorkItem& item) {
  const std::string stem = frameStem(item);
  std::vector<std::pair<fs::path, std::string>> where;
  if (item.set == SetKind::Positives) where = {{dir / "train/pos", "p" + stem + "_"}};
  if (item.set == SetKind::Negatives)
    where = {{dir / "train/neg", "n" + stem + "_"},
             {dir / "train/neg", "c" + stem + "_"},
             {dir / "train/neg", "f" + stem + "."}};
  int removed = 0;
  std::error_code ec;
  for (const auto& [folder, prefix] : where) {
    if (!fs::is_directory(folder, ec)) continue;
    std::vector<fs::path> found;
    for (const auto& e : fs::directory_iterator(folder))
      if (e.is_regular_file() && e.path().filename().string().rfind(prefix, 0) == 0)
        found.push_back(e.path());
    for (const fs::path& f : found) removed += fs::remove(f, ec) ? 1 : 0;
  }
  return removed;
}

// mergeDataset(): surplus items that ran (in another shard than the records
// that make them surplus, or in flight when the quota was reached) lose
// their files, then get the record a run that skipped them writes. In that
// order: a kill in between leaves a record whose files are gone, an
// incomplete item that the next run skips as surplus or renders again (and
// its merge rewrites), never a file that no record lists; the files of a
// surplus item that no record listed are removed too (removeSurplusLeftovers).
// Returns how many were rewritten; adds the leftovers removed to `leftovers`.
int rewriteSurplusItems(const fs::path& dir, const std::vector<WorkItem>& plan,
                        std::vector<nlohmann::json>& records, int wantPos, int wantNeg,
                        int& leftovers) {
  int rewritten = 0;
  for (SetKind set : {SetKind::Positives, SetKind::Negatives}) {
    const int quota = set == SetKind::Positives ? wantPos : wantNeg;
    const char* key = set == SetKind::Positives ? "positives" : "negatives";
    long before = 0;
    for (std::size_t i = 0; i < plan.size(); ++i) {
      if (plan[i].set != set) continue;
      nlohmann::json& r = records[i];
      // A whole negative frame (the first full_frames) is kept whatever the count.
      const bool surplus = provesSurplus(quota, 0, plan[i], before) && !r.contains("background");
      const fs::path rel = recordPath(plan[i]);
      if (isSurplusRecord(r) && !surplus)
        throw std::runtime_error(
            (dir / rel).string() + ": marked surplus, but the set's earlier items hold only " +
            std::to_string(before) + " of the " + std::to_string(quota) +
            " crops asked for (were items removed?); delete this record and run again");
      if (surplus && !isSurplusRecord(r)) {
        std::error_code ec;
        for (auto it = r.at("files").begin(); it != r.at("files").end(); ++it)
          fs::remove(resolveInside(dir, it.key(), "item record", "/files"), ec);
        r = surplusRecord(plan[i]);
        writeFileAtomic(dir / rel, dumpJson(r));
        ++rewritten;
      }
      if (surplus) leftovers += removeSurplusLeftovers(dir, plan[i]);
      before += static_cast<long>(r.at(key).size());
    }
  }
  return rewritten;
}

// An exclusive advisory lock on DIR/.merge.lock for the length of a merge.
// Shards run at the same time may each find the plan complete and merge;
// one merge rewriting a surplus item (its files removed, then its record)
// would make the other's checksum check see that item incomplete, so
// merges of one dataset take turns. The file is hidden: not part of the
// dataset's file list.
class MergeLock {
 public:
  explicit MergeLock(const fs::path& dir) {
    const fs::path p = dir / ".merge.lock";
    fd_ = ::open(p.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (fd_ < 0)
      throw std::runtime_error("cannot open " + p.string() + ": " + std::strerror(errno));
    while (::flock(fd_, LOCK_EX) != 0)
      if (errno != EINTR) {
        const int e = errno;
        ::close(fd_);
        throw std::runtime_error("cannot lock " + p.string() + ": " + std::strerror(e));
      }
  }
  ~MergeLock() { ::close(fd_); }  // closing releases the lock
  MergeLock(const MergeLock&) = delete;
  MergeLock& operator=(const MergeLock&) = delete;

 private:
  int fd_ = -1;
};

}  // namespace

MergeSummary mergeDataset(const fs::path& dir) {
  fs::path planPath = dir / "plan.json";
  nlohmann::json planJson;
  try {
    planJson = nlohmann::json::parse(readFile(planPath));
  } catch (const nlohmann::json::exception& e) {
    throw InputError(planPath.string() + ": not a dataset plan (" + e.what() + ")");
  }
  if (planJson.value("format", "") != kPlanFormat)
    throw InputError(planPath.string() + ": /format: expected \"" + kPlanFormat + "\"");
  std::vector<WorkItem> plan = planFromJson(planJson);

  const MergeLock lock(dir);
  std::vector<nlohmann::json> records;
  std::vector<WorkItem> missing;
  for (const WorkItem& w : plan) {
    auto r = readCompleteRecord(dir, w);
    if (!r)
      missing.push_back(w);
    else
      records.push_back(std::move(*r));
  }
  if (!missing.empty()) {
    std::string list;
    for (std::size_t i = 0; i < missing.size() && i < 5; ++i)
      list += std::string(i ? ", " : "") + setName(missing[i].set) + " " +
              std::to_string(missing[i].index);
    throw std::runtime_error(dir.string() + ": " + std::to_string(missing.size()) + " of " +
                             std::to_string(plan.size()) + " items are not complete (" + list +
                             (missing.size() > 5 ? ", ..." : "") +
                             "); run the missing shards first");
  }

  MergeSummary sum;
  sum.staleTemporariesRemoved = removeStaleItemTemporaries(dir);
  const int wantPos = planJson.at("counts").at("positives").get<int>();
  const int wantNeg = planJson.at("counts").at("negatives").get<int>();
  const cv::Size sample(planJson.at("sample_size").at(0).get<int>(),
                        planJson.at("sample_size").at(1).get<int>());
  const cv::Size vecSize(planJson.at("vec_size").at(0).get<int>(),
                         planJson.at("vec_size").at(1).get<int>());
  const std::string category = planJson.at("category").get<std::string>();
  const std::string name = planJson.at("name").get<std::string>();
  const std::uint64_t seed = planJson.at("seed").get<std::uint64_t>();
  sum.surplusRewritten =
      rewriteSurplusItems(dir, plan, records, wantPos, wantNeg, sum.surplusLeftoversRemoved);

  // Positives and negatives in item order, the first `count` of each.
  std::vector<nlohmann::json> pos, neg, centred, backgrounds;
  std::vector<nlohmann::json> val, test;
  for (std::size_t i = 0; i < plan.size(); ++i) {
    const auto& r = records[i];
    switch (plan[i].set) {
      case SetKind::Positives:
        for (const auto& p : r.at("positives"))
          if (static_cast<int>(pos.size()) < wantPos) pos.push_back(p);
        break;
      case SetKind::Negatives:
        for (const auto& n : r.at("negatives"))
          if (static_cast<int>(neg.size()) < wantNeg) neg.push_back(n);
        for (const auto& c : r.value("centred", nlohmann::json::array())) centred.push_back(c);
        if (r.contains("background")) backgrounds.push_back(r.at("background"));
        break;
      case SetKind::Validation:
        val.push_back(r);
        break;
      case SetKind::Test:
        test.push_back(r);
        break;
    }
  }
  sum.positives = static_cast<int>(pos.size());
  sum.negatives = static_cast<int>(neg.size());
  sum.positivesShort = wantPos - sum.positives;
  sum.negativesShort = wantNeg - sum.negatives;
  sum.validationFrames = static_cast<int>(val.size());
  sum.testFrames = static_cast<int>(test.size());

  std::vector<cv::Mat> posImages, negImages;
  if (!pos.empty()) {
    std::vector<InfoEntry> info;
    VecWriter vec(dir / "train" / "positives.vec", vecSize.width, vecSize.height);
    CocoDataset coco;
    coco.info = {name + " positive crops", PROJMARK_VERSION, ""};
    coco.categories = {{1, category}};
    std::int64_t id = 0;
    for (const auto& p : pos) {
      // Records are files on disk: a damaged one must not make us read outside DIR.
      fs::path file = resolveInside(dir, p.at("file").get<std::string>(), "item record", "/file");
      cv::Mat img = readGrey8(file);
      posImages.push_back(img);
      // The object is the whole crop: the marker with its background at the
      // primitive-to-background ratio (paper Sect. 3.3), as the .vec holds it.
      info.push_back({file, {cv::Rect(0, 0, img.cols, img.rows)}});
      vec.add(vecSample(img, vecSize));
      ++id;
      fs::path rel = fs::path(p.at("file").get<std::string>()).lexically_relative("train");
      CocoImage im;
      im.id = id;
      im.fileName = rel.generic_string();
      im.width = img.cols;
      im.height = img.rows;
      im.attributes = attributesFromRecord(p.at("attributes"));
      coco.images.push_back(std::move(im));
      coco.annotations.push_back(annotationFromRecord(p, id, id));
    }
    writeInfoFile(dir / "train" / "info.dat", info);
    vec.commit();
    // Boxes scaled into the crops: sub-pixel, so written as reals.
    writeCoco(dir / "train" / "positives.json", coco, CocoGeometry::Reals);
  }
  if (!neg.empty()) {
    std::vector<fs::path> bg;
    for (const auto& n : neg) {
      fs::path file = resolveInside(dir, n.at("file").get<std::string>(), "item record", "/file");
      bg.push_back(file);
      negImages.push_back(readGrey8(file));
    }
    // The centred crops of every frame that is not surplus (not counted in
    // negatives.count), then the full negative frames.
    for (const auto& c : centred)
      bg.push_back(resolveInside(dir, c.at("file").get<std::string>(), "item record", "/file"));
    sum.centredNegatives = static_cast<int>(centred.size());
    for (const auto& b : backgrounds)
      bg.push_back(resolveInside(dir, b.at("file").get<std::string>(), "item record", "/file"));
    sum.backgroundFrames = static_cast<int>(backgrounds.size());
    // The user's photographs last (generate wrote them, the plan lists them).
    for (const auto& u : planJson.value("user_negatives", nlohmann::json::array())) {
      fs::path file =
          resolveInside(dir, u.at("file").get<std::string>(), "plan", "/user_negatives");
      if (!fs::exists(file))
        throw InputError(file.string() + ": missing user negative (run projmark generate again)");
      bg.push_back(file);
      ++sum.userNegatives;
    }
    writeBackgroundList(dir / "train" / "bg.txt", bg);
  }
  for (auto [records2, folder, label, markers] :
       {std::tuple{&val, "val", "validation", &sum.validationMarkers},
        std::tuple{&test, "test", "test", &sum.testMarkers}}) {
    if (records2->empty()) continue;
    CocoDataset coco = cocoFromRecords(*records2, category, name, label);
    *markers = static_cast<int>(coco.annotations.size());
    // Boxes on the pixel grid, areas counting pixels: written as integers.
    writeCoco(dir / folder / "annotations.json", coco, CocoGeometry::Integers);
    std::vector<InfoEntry> info;
    for (const auto& r : *records2) {
      InfoEntry e;
      e.image = dir / folder / r.at("frame").at("file_name").get<std::string>();
      for (const auto& a : r.at("frame").at("annotations")) {
        const auto& b = a.at("bbox");
        e.boxes.emplace_back(b.at(0).get<int>(), b.at(1).get<int>(), b.at(2).get<int>(),
                             b.at(3).get<int>());
      }
      // info.dat cannot express an image without objects.
      if (!e.boxes.empty()) info.push_back(std::move(e));
    }
    if (!info.empty()) writeInfoFile(dir / folder / "info.dat", info);
  }

  // Contact sheet: up to 24 random positives, then up to 24 random negatives.
  {
    Rng rng{seed, 0xC0117AC7ull};
    auto pick = [&](const std::vector<cv::Mat>& from, std::vector<cv::Mat>& to) {
      std::vector<std::size_t> idx(from.size());
      for (std::size_t i = 0; i < idx.size(); ++i) idx[i] = i;
      for (std::size_t i = 0; i + 1 < idx.size(); ++i)
        std::swap(idx[i], idx[i + rng.below(idx.size() - i)]);
      for (std::size_t i = 0; i < idx.size() && i < 24; ++i) to.push_back(from[idx[i]]);
    };
    std::vector<cv::Mat> tiles;
    pick(posImages, tiles);
    // Start the negatives on a fresh row.
    while (tiles.size() % 8) tiles.push_back(cv::Mat(sample, CV_8UC1, cv::Scalar(128)));
    pick(negImages, tiles);
    if (!tiles.empty()) writePngAtomic(dir / "contact_sheet.png", contactSheet(tiles, sample, 8));
  }

  nlohmann::json files = nlohmann::json::object();
  for (const std::string& rel : listFiles(dir)) files[rel] = sha256File(dir / rel);
  nlohmann::json manifest = {
      {"format", "projmark-dataset-manifest/1"},
      {"projmark_version", planJson.at("projmark_version")},
      {"name", name},
      {"seed", seed},
      {"spec", planJson.at("spec")},
      {"counts",
       {{"positives", sum.positives},
        {"negatives", sum.negatives},
        {"validation_frames", sum.validationFrames},
        {"validation_markers", sum.validationMarkers},
        {"test_frames", sum.testFrames},
        {"test_markers", sum.testMarkers}}},
      {"shortfall", {{"positives", sum.positivesShort}, {"negatives", sum.negativesShort}}},
      {"items", plan.size()},
      {"files", files}};
  if (sum.backgroundFrames > 0) manifest["counts"]["background_frames"] = sum.backgroundFrames;
  if (sum.centredNegatives > 0) manifest["counts"]["centred_negatives"] = sum.centredNegatives;
  if (sum.userNegatives > 0) manifest["counts"]["user_negatives"] = sum.userNegatives;
  writeFileAtomic(dir / "manifest.json", dumpJson(manifest));
  return sum;
}

}  // namespace projmark
