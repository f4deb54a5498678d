#include "core/more_negatives.h"

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/rng.h"
#include "core/vec_file.h"

namespace projmark {

nlohmann::json moreNegativesSpec(const std::filesystem::path& file, int frames) {
  nlohmann::json spec;
  try {
    spec = nlohmann::json::parse(readFile(file));
  } catch (const nlohmann::json::exception& e) {
    throwInputError(file.string(), "", std::string("not valid JSON: ") + e.what());
  }
  if (!spec.is_object()) throwInputError(file.string(), "", "expected a dataset spec object");
  const std::filesystem::path base = std::filesystem::absolute(file).parent_path();
  auto absolute = [&](const std::string& p) {
    const std::filesystem::path path(p);
    return path.is_absolute() ? p : (base / path).lexically_normal().string();
  };
  if (!spec.contains("name")) spec["name"] = file.stem().string();
  if (spec["name"].is_string()) spec["name"] = spec["name"].get<std::string>() + "-more-negatives";
  for (const char* k : {"positives", "validation", "test"}) spec.erase(k);
  if (spec.contains("marker") && spec["marker"].is_object() &&
      spec["marker"].contains("template") && spec["marker"]["template"].is_string())
    spec["marker"]["template"] = absolute(spec["marker"]["template"].get<std::string>());
  if (!spec.contains("negatives")) spec["negatives"] = nlohmann::json::object();
  nlohmann::json& n = spec["negatives"];
  if (!n.is_object()) throwInputError(file.string(), "/negatives", "expected an object");
  if (n.contains("parts") && n["parts"].is_array())
    for (auto& part : n["parts"])
      if (part.is_string()) {
        const std::string v = part.get<std::string>();
        // A name with a '/' or an extension is a glTF path relative to the spec.
        if (v.find('/') != std::string::npos || std::filesystem::path(v).has_extension())
          part = absolute(v);
      }
  n.erase("photos");
  n["count"] = 1;
  n["full_frames"] = frames;
  n["spare_frames"] = 0;
  return spec;
}

std::vector<std::filesystem::path> roundBackgrounds(const std::filesystem::path& roundDir,
                                                    int frames) {
  const std::filesystem::path manifest = roundDir / "manifest.json", bg = roundDir / "train/bg.txt";
  long crops = 0;
  try {
    crops = nlohmann::json::parse(readFile(manifest)).at("counts").at("negatives").get<long>();
  } catch (const nlohmann::json::exception& e) {
    throwInputError(manifest.string(), "/counts/negatives",
                    std::string("expected the round's crop count: ") + e.what());
  }
  const std::vector<std::filesystem::path> list = readBackgroundList(bg);
  if (crops < 0 || static_cast<long>(list.size()) < crops + frames)
    throwInputError(bg.string(), "",
                    "expected " + std::to_string(crops) + " crops and then at least " +
                        std::to_string(frames) + " whole frames, found " +
                        std::to_string(list.size()) + " lines");
  return {list.begin() + crops, list.end()};
}

std::uint64_t moreNegativesSeed(std::uint64_t seed, int round) {
  return hashKey({seed, 0x6D6F72656E6567ull, static_cast<std::uint64_t>(round)}) &
         ((std::uint64_t{1} << 53) - 1);
}

}  // namespace projmark
