#include "trainer/cascade.h"

#include <opencv2/core/persistence.hpp>

#include <cmath>
#include <iomanip>
#include <locale>
#include <set>
#include <sstream>
#include <stdexcept>
#include <unordered_map>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/opencv_xml.h"

namespace projmark::trainer {

int featureCount(const CascadeParams& p) {
  return static_cast<int>(p.featureType == FeatureType::Lbp
                              ? enumerateLbpFeatures(p.window).size()
                              : enumerateHaarFeatures(p.window, p.mode).size());
}

LbpCascadeEvaluator::LbpCascadeEvaluator(const std::vector<Stage>& stages,
                                         const std::vector<LbpFeature>& features, int stride) {
  for (const Stage& s : stages) {
    for (const WeakTree& t : s.weak) {
      treeNode_.push_back(static_cast<int>(nodes_.size()));
      treeLeaf_.push_back(static_cast<int>(leaves_.size()));
      for (std::size_t k = 0; k < t.nodes.size(); ++k)
        nodes_.push_back({compileLbp(features.at(t.nodes[k].feature), stride), t.subsets.at(k),
                          t.nodes[k].left, t.nodes[k].right});
      leaves_.insert(leaves_.end(), t.leaves.begin(), t.leaves.end());
    }
    stageEnd_.push_back(static_cast<int>(treeNode_.size()));
    stageThreshold_.push_back(s.threshold);
  }
}

bool LbpCascadeEvaluator::accepts(const int* sum) const {
  int tree = 0;
  for (std::size_t s = 0; s < stageEnd_.size(); ++s) {
    double score = 0;
    for (; tree < stageEnd_[s]; ++tree) {
      const Node* base = &nodes_[treeNode_[tree]];
      int idx = 0;
      while (true) {
        const Node& n = base[idx];
        idx = inSubset(n.subset, n.feature.eval(sum)) ? n.left : n.right;
        if (idx <= 0) break;
      }
      score += leaves_[treeLeaf_[tree] - idx];
    }
    if (score < stageThreshold_[s]) return false;
  }
  return true;
}

CascadeEvaluator::CascadeEvaluator(const std::vector<Stage>& stages,
                                   const std::vector<HaarFeature>& features, int stride) {
  for (const Stage& s : stages) {
    for (const WeakTree& t : s.weak) {
      treeNode_.push_back(static_cast<int>(nodes_.size()));
      treeLeaf_.push_back(static_cast<int>(leaves_.size()));
      for (const TreeNode& n : t.nodes)
        nodes_.push_back(
            {compileFeature(features.at(n.feature), stride), n.threshold, n.left, n.right});
      leaves_.insert(leaves_.end(), t.leaves.begin(), t.leaves.end());
    }
    stageEnd_.push_back(static_cast<int>(treeNode_.size()));
    stageThreshold_.push_back(s.threshold);
  }
}

bool CascadeEvaluator::accepts(const int* sum, const int* tilted, float norm) const {
  int tree = 0;
  for (std::size_t s = 0; s < stageEnd_.size(); ++s) {
    double score = 0;
    for (; tree < stageEnd_[s]; ++tree) {
      const Node* base = &nodes_[treeNode_[tree]];
      int idx = 0;
      while (true) {
        const Node& n = base[idx];
        const float v = n.feature.eval(sum, tilted) * norm;
        idx = v < n.threshold ? n.left : n.right;
        if (idx <= 0) break;
      }
      score += leaves_[treeLeaf_[tree] - idx];
    }
    if (score < stageThreshold_[s]) return false;
  }
  return true;
}

namespace {

void writeStageParams(cv::FileStorage& fs, const CascadeParams& p) {
  fs << "stageType"
     << "BOOST";
  fs << "featureType" << std::string(featureTypeName(p.featureType));
  fs << "height" << p.window.height;
  fs << "width" << p.window.width;
  fs << "stageParams"
     << "{";
  fs << "boostType" << std::string(boostTypeName(p.stage.boost));
  fs << "minHitRate" << static_cast<float>(p.stage.minHitRate);
  fs << "maxFalseAlarm" << static_cast<float>(p.stage.maxFalseAlarm);
  fs << "weightTrimRate" << p.stage.weightTrimRate;
  fs << "maxDepth" << p.stage.maxDepth;
  fs << "maxWeakCount" << p.stage.maxWeakCount << "}";
  fs << "featureParams"
     << "{";
  if (p.featureType == FeatureType::Lbp) {
    fs << "maxCatCount" << 256;
    fs << "featSize" << 1 << "}";
  } else {
    fs << "maxCatCount" << 0;
    fs << "featSize" << 1;
    fs << "mode" << std::string(haarModeName(p.mode)) << "}";
  }
}

void writeStageBody(cv::FileStorage& fs, const Stage& s,
                    const std::unordered_map<int, int>* remap) {
  fs << "maxWeakCount" << static_cast<int>(s.weak.size());
  fs << "stageThreshold" << s.threshold;
  fs << "weakClassifiers"
     << "[";
  for (const WeakTree& t : s.weak) {
    fs << "{"
       << "internalNodes"
       << "[:";
    for (std::size_t k = 0; k < t.nodes.size(); ++k) {
      const TreeNode& n = t.nodes[k];
      fs << n.left << n.right << (remap ? remap->at(n.feature) : n.feature);
      if (t.subsets.empty())
        fs << n.threshold;
      else
        for (int word : t.subsets[k]) fs << word;
    }
    fs << "]"
       << "leafValues"
       << "[:";
    for (float l : t.leaves) fs << l;
    fs << "]"
       << "}";
  }
  fs << "]";
}

cv::FileStorage openForWriting() {
  return cv::FileStorage(".xml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY);
}

}  // namespace

std::string cascadeXml(const Cascade& c) {
  const bool lbp = c.params.featureType == FeatureType::Lbp;
  const auto all =
      lbp ? std::vector<HaarFeature>{} : enumerateHaarFeatures(c.params.window, c.params.mode);
  const auto allLbp = lbp ? enumerateLbpFeatures(c.params.window) : std::vector<LbpFeature>{};
  std::set<int> used;
  for (const Stage& s : c.stages)
    for (const WeakTree& t : s.weak)
      for (const TreeNode& n : t.nodes) used.insert(n.feature);
  std::unordered_map<int, int> remap;
  for (int f : used) remap.emplace(f, static_cast<int>(remap.size()));

  cv::FileStorage fs = openForWriting();
  fs << "cascade"
     << "{";
  writeStageParams(fs, c.params);
  fs << "stageNum" << static_cast<int>(c.stages.size());
  fs << "stages"
     << "[";
  for (const Stage& s : c.stages) {
    fs << "{";
    writeStageBody(fs, s, &remap);
    fs << "}";
  }
  fs << "]";
  fs << "features"
     << "[";
  for (int f : used) {
    if (lbp) {
      const LbpFeature& l = allLbp.at(f);
      fs << "{"
         << "rect"
         << "[:" << l.x << l.y << l.bw << l.bh << "]"
         << "}";
      continue;
    }
    const HaarFeature& h = all.at(f);
    fs << "{"
       << "rects"
       << "[";
    for (int k = 0; k < h.count; ++k) {
      const HaarRect& r = h.rects[k];
      fs << "[:" << r.x << r.y << r.w << r.h << r.weight << "]";
    }
    fs << "]"
       << "tilted" << (h.tilted ? 1 : 0) << "}";
  }
  fs << "]";
  fs << "}";
  return fs.releaseAndGetString();
}

namespace {

// Shortest decimal that reads back as the same float.
std::string exactFloat(float v) {
  std::ostringstream o;
  o.imbue(std::locale::classic());
  o << std::setprecision(9) << v;
  return o.str();
}

// One node of the old format's tree: a child is either another node of the
// same tree (left_node/right_node, its index in the list) or a leaf value.
void writeHaarChild(std::ostringstream& o, const char* side, int child, const WeakTree& t,
                    const std::string& pad) {
  if (child > 0)
    o << pad << "<" << side << "_node>" << child << "</" << side << "_node>\n";
  else
    o << pad << "<" << side << "_val>" << exactFloat(t.leaves.at(-child)) << "</" << side
      << "_val>\n";
}

}  // namespace

std::string haarCascadeXml(const Cascade& c) {
  if (c.params.featureType != FeatureType::Haar)
    throw std::invalid_argument("the opencv_haartraining format holds Haar cascades only");
  const auto all = enumerateHaarFeatures(c.params.window, c.params.mode);
  std::ostringstream o;
  o << "<?xml version=\"1.0\"?>\n<opencv_storage>\n"
    << "<!-- projmark train -baseFormatSave: the opencv_haartraining format -->\n"
    << "<cascade type_id=\"opencv-haar-classifier\">\n"
    << "  <size>" << c.params.window.width << " " << c.params.window.height << "</size>\n"
    << "  <stages>\n";
  for (std::size_t s = 0; s < c.stages.size(); ++s) {
    const Stage& st = c.stages[s];
    o << "    <_>\n      <!-- stage " << s << " -->\n      <trees>\n";
    for (std::size_t k = 0; k < st.weak.size(); ++k) {
      const WeakTree& t = st.weak[k];
      o << "        <_>\n          <!-- tree " << k << " -->\n";
      for (const TreeNode& n : t.nodes) {
        const HaarFeature& h = all.at(n.feature);
        o << "          <_>\n            <feature>\n              <rects>\n";
        for (int r = 0; r < h.count; ++r) {
          const HaarRect& hr = h.rects[r];
          o << "                <_>" << hr.x << " " << hr.y << " " << hr.w << " " << hr.h << " "
            << exactFloat(hr.weight) << "</_>\n";
        }
        o << "              </rects>\n              <tilted>" << (h.tilted ? 1 : 0)
          << "</tilted>\n            </feature>\n"
          << "            <threshold>" << exactFloat(n.threshold) << "</threshold>\n";
        writeHaarChild(o, "left", n.left, t, "            ");
        writeHaarChild(o, "right", n.right, t, "            ");
        o << "          </_>\n";
      }
      o << "        </_>\n";
    }
    o << "      </trees>\n      <stage_threshold>" << exactFloat(st.threshold)
      << "</stage_threshold>\n      <parent>" << static_cast<int>(s) - 1
      << "</parent>\n      <next>-1</next>\n    </_>\n";
  }
  o << "  </stages>\n</cascade>\n</opencv_storage>\n";
  return o.str();
}

std::string paramsXml(const CascadeParams& p) {
  cv::FileStorage fs = openForWriting();
  fs << "params"
     << "{";
  writeStageParams(fs, p);
  fs << "projmark"
     << "{";
  fs << "seed" << std::to_string(p.projmark.seed);
  fs << "rotateDeg" << p.projmark.rotateDeg;
  fs << "rotateCopies" << p.projmark.rotateCopies;
  fs << "negScaleFactor" << p.projmark.negScaleFactor;
  fs << "negStride" << p.projmark.negStride;
  fs << "numPos" << p.projmark.numPos;
  fs << "numNeg" << p.projmark.numNeg;
  // Only when not the default, so params.xml of dense runs keep their bytes.
  if (p.projmark.negSampling != NegSampling::Dense)
    fs << "negSampling" << std::string(negSamplingName(p.projmark.negSampling));
  if (p.projmark.negTransforms != 1) fs << "negTransforms" << p.projmark.negTransforms;
  fs << "minSplitSamples" << p.stage.minSplitSamples << "}";
  fs << "}";
  return fs.releaseAndGetString();
}

std::string stageXml(const Stage& s, int index) {
  cv::FileStorage fs = openForWriting();
  fs << "stage" + std::to_string(index) << "{";
  writeStageBody(fs, s, nullptr);
  fs << "}";
  return fs.releaseAndGetString();
}

void writeCascade(const std::filesystem::path& file, const Cascade& c, CascadeFormat format) {
  writeFileAtomic(file, format == CascadeFormat::Haar ? haarCascadeXml(c) : cascadeXml(c));
}
void writeParams(const std::filesystem::path& file, const CascadeParams& p) {
  writeFileAtomic(file, paramsXml(p));
}
void writeStage(const std::filesystem::path& file, const Stage& s, int index) {
  writeFileAtomic(file, stageXml(s, index));
}

namespace {

cv::FileStorage openForReading(const std::filesystem::path& file) {
  std::string text = readFile(file);  // InputError if missing
  // Text OpenCV's parser would crash on is refused first (core/opencv_xml.h).
  if (const std::string problem = openCvXmlProblem(text); !problem.empty())
    throwInputError(file.string(), "", problem);
  try {
    cv::FileStorage fs(text, cv::FileStorage::READ | cv::FileStorage::MEMORY);
    if (!fs.isOpened()) throwInputError(file.string(), "", "not an OpenCV XML file");
    return fs;
  } catch (const cv::Exception& e) {
    throwInputError(file.string(), "", std::string("cannot parse: ") + e.what());
  }
}

[[noreturn]] void bad(const std::filesystem::path& file, const std::string& node,
                      const std::string& what) {
  throwInputError(file.string(), node, what);
}

double number(const std::filesystem::path& file, const cv::FileNode& n, const std::string& where) {
  if (!n.isReal() && !n.isInt()) bad(file, where, "expected a number");
  const double v = static_cast<double>(n);
  // Callers cast to int/float: a huge or non-finite value would be undefined
  // behaviour there (found by fuzz/fuzz_cascade_xml).
  if (!std::isfinite(v) || std::abs(v) > 1e9)
    bad(file, where, "expected a finite number of magnitude <= 1e9");
  return v;
}

std::string text(const std::filesystem::path& file, const cv::FileNode& n,
                 const std::string& where) {
  if (!n.isString()) bad(file, where, "expected a string");
  return static_cast<std::string>(n);
}

}  // namespace

CascadeParams readParams(const std::filesystem::path& file) try {
  cv::FileStorage fs = openForReading(file);
  cv::FileNode p = fs["params"];
  if (!p.isMap()) bad(file, "/params", "expected the params node traincascade writes");
  CascadeParams out;
  if (text(file, p["stageType"], "/params/stageType") != "BOOST")
    bad(file, "/params/stageType", "expected BOOST");
  out.featureType = parseFeatureType(text(file, p["featureType"], "/params/featureType"),
                                     file.string(), "/params/featureType");
  out.window.height = static_cast<int>(number(file, p["height"], "/params/height"));
  out.window.width = static_cast<int>(number(file, p["width"], "/params/width"));
  cv::FileNode sp = p["stageParams"];
  out.stage.boost = parseBoostType(text(file, sp["boostType"], "/params/stageParams/boostType"),
                                   file.string(), "/params/stageParams/boostType");
  if (out.featureType == FeatureType::Haar)
    out.mode = parseHaarMode(text(file, p["featureParams"]["mode"], "/params/featureParams/mode"),
                             file.string(), "/params/featureParams/mode");
  out.stage.minHitRate =
      static_cast<float>(number(file, sp["minHitRate"], "/params/stageParams/minHitRate"));
  out.stage.maxFalseAlarm =
      static_cast<float>(number(file, sp["maxFalseAlarm"], "/params/stageParams/maxFalseAlarm"));
  out.stage.weightTrimRate =
      number(file, sp["weightTrimRate"], "/params/stageParams/weightTrimRate");
  out.stage.maxDepth =
      static_cast<int>(number(file, sp["maxDepth"], "/params/stageParams/maxDepth"));
  out.stage.maxWeakCount =
      static_cast<int>(number(file, sp["maxWeakCount"], "/params/stageParams/maxWeakCount"));
  cv::FileNode pm = p["projmark"];
  if (pm.isMap()) {
    try {
      out.projmark.seed = std::stoull(text(file, pm["seed"], "/params/projmark/seed"));
    } catch (const std::logic_error&) {
      bad(file, "/params/projmark/seed", "expected an unsigned integer");
    }
    out.projmark.rotateDeg = number(file, pm["rotateDeg"], "/params/projmark/rotateDeg");
    out.projmark.rotateCopies =
        static_cast<int>(number(file, pm["rotateCopies"], "/params/projmark/rotateCopies"));
    out.projmark.negScaleFactor =
        number(file, pm["negScaleFactor"], "/params/projmark/negScaleFactor");
    out.projmark.negStride =
        static_cast<int>(number(file, pm["negStride"], "/params/projmark/negStride"));
    out.projmark.numPos = static_cast<int>(number(file, pm["numPos"], "/params/projmark/numPos"));
    out.projmark.numNeg = static_cast<int>(number(file, pm["numNeg"], "/params/projmark/numNeg"));
    out.stage.minSplitSamples =
        static_cast<int>(number(file, pm["minSplitSamples"], "/params/projmark/minSplitSamples"));
    if (!pm["negSampling"].empty()) {
      out.projmark.negSampling =
          parseNegSampling(text(file, pm["negSampling"], "/params/projmark/negSampling"),
                           file.string(), "/params/projmark/negSampling");
    }
    if (!pm["negTransforms"].empty()) {
      const double t = number(file, pm["negTransforms"], "/params/projmark/negTransforms");
      if (!(t >= 1 && t <= 8) || t != std::floor(t) || !isNegTransformCount(static_cast<int>(t)))
        bad(file, "/params/projmark/negTransforms", "expected 1, 2, 4 or 8");
      out.projmark.negTransforms = static_cast<int>(t);
    }
  }
  return out;
} catch (const cv::Exception& e) {
  // cv::FileNode asserts on nodes of the wrong kind (a sequence where a map
  // belongs): a malformed file, not a program error.
  bad(file, "", std::string("unexpected node structure: ") + e.what());
}

Stage readStage(const std::filesystem::path& file, int index, int numFeatures,
                bool categorical) try {
  const std::size_t perNode = categorical ? 11 : 4;
  cv::FileStorage fs = openForReading(file);
  const std::string root = "stage" + std::to_string(index);
  cv::FileNode s = fs[root];
  if (!s.isMap()) bad(file, "/" + root, "expected the stage node");
  Stage out;
  out.threshold =
      static_cast<float>(number(file, s["stageThreshold"], "/" + root + "/stageThreshold"));
  cv::FileNode weak = s["weakClassifiers"];
  if (!weak.isSeq()) bad(file, "/" + root + "/weakClassifiers", "expected a sequence");
  for (int k = 0; k < static_cast<int>(weak.size()); ++k) {
    const std::string where = "/" + root + "/weakClassifiers/" + std::to_string(k);
    cv::FileNode in = weak[k]["internalNodes"], lv = weak[k]["leafValues"];
    if (!in.isSeq() || in.size() % perNode != 0 || in.size() == 0 || !lv.isSeq())
      bad(file, where,
          "expected internalNodes (" + std::to_string(perNode) +
              " numbers per node) and leafValues");
    WeakTree t;
    for (std::size_t j = 0; j < lv.size(); ++j)
      t.leaves.push_back(static_cast<float>(lv[static_cast<int>(j)]));
    const int nn = static_cast<int>(in.size() / perNode);
    for (int j = 0; j < nn; ++j) {
      const int b = static_cast<int>(perNode) * j;
      TreeNode n;
      n.left = static_cast<int>(in[b]);
      n.right = static_cast<int>(in[b + 1]);
      n.feature = static_cast<int>(in[b + 2]);
      if (categorical) {
        CodeSubset sub{};
        for (int k = 0; k < 8; ++k) {
          const cv::FileNode word = in[b + 3 + k];
          const double v = word.isInt() || word.isReal() ? static_cast<double>(word) : 0.5;
          if (!std::isfinite(v) || v != std::floor(v) || v < -2147483648.0 || v > 2147483647.0)
            bad(file, where + "/internalNodes", "expected 32-bit integer subset words");
          sub[k] = static_cast<int>(v);
        }
        t.subsets.push_back(sub);
      } else {
        n.threshold = static_cast<float>(in[b + 3]);
      }
      auto okChild = [&](int c) { return c > 0 ? c < nn : -c < static_cast<int>(t.leaves.size()); };
      if (n.feature < 0 || n.feature >= numFeatures || !okChild(n.left) || !okChild(n.right))
        bad(file, where + "/internalNodes",
            "node " + std::to_string(j) + " refers to a missing feature, node or leaf");
      t.nodes.push_back(n);
    }
    out.weak.push_back(std::move(t));
  }
  if (out.weak.empty()) bad(file, "/" + root, "expected at least one weak classifier");
  return out;
} catch (const cv::Exception& e) {
  bad(file, "", std::string("unexpected node structure: ") + e.what());
}

std::vector<std::string> paramDifferences(const CascadeParams& a, const CascadeParams& b) {
  std::vector<std::string> d;
  auto check = [&](bool same, const std::string& name) {
    if (!same) d.push_back(name);
  };
  auto close = [](double x, double y) {
    return std::abs(x - y) <= 1e-6 * std::max(1.0, std::abs(x));
  };
  check(a.window == b.window, "w/h");
  check(a.featureType == b.featureType, "featureType");
  check(a.featureType == FeatureType::Lbp || a.mode == b.mode, "mode");
  check(a.stage.boost == b.stage.boost, "bt");
  check(close(a.stage.minHitRate, b.stage.minHitRate), "minHitRate");
  check(close(a.stage.maxFalseAlarm, b.stage.maxFalseAlarm), "maxFalseAlarmRate");
  check(close(a.stage.weightTrimRate, b.stage.weightTrimRate), "weightTrimRate");
  check(a.stage.maxDepth == b.stage.maxDepth, "maxDepth");
  check(a.stage.maxWeakCount == b.stage.maxWeakCount, "maxWeakCount");
  check(a.stage.minSplitSamples == b.stage.minSplitSamples, "minSplitSamples");
  check(a.projmark.seed == b.projmark.seed, "--seed");
  check(close(a.projmark.rotateDeg, b.projmark.rotateDeg), "--rotate-deg");
  check(a.projmark.rotateCopies == b.projmark.rotateCopies, "--rotate-copies");
  check(close(a.projmark.negScaleFactor, b.projmark.negScaleFactor), "--neg-scale-factor");
  check(a.projmark.negStride == b.projmark.negStride, "--neg-stride");
  check(a.projmark.numPos == b.projmark.numPos, "numPos");
  check(a.projmark.numNeg == b.projmark.numNeg, "numNeg");
  check(a.projmark.negSampling == b.projmark.negSampling, "--neg-sampling");
  check(a.projmark.negTransforms == b.projmark.negTransforms, "--neg-transforms");
  return d;
}

}  // namespace projmark::trainer
