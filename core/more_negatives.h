// Hard-negative bootstrapping rounds (`projmark train --more-negatives SPEC`,
// bench_transfer --more-negatives-rounds): the dataset spec a round renders
// and its generator seed. Plain JSON, so the trainer (which links no
// generator) and the benchmarks derive the same spec.
#pragma once

#include <cstdint>
#include <filesystem>
#include <vector>

#include <nlohmann/json.hpp>

namespace projmark {

// The given dataset spec with its negatives only, every planned frame
// written whole (full_frames; count 1 is the smallest the generator accepts
// with full frames, its one crop is not used), the user's photographs
// dropped (they would repeat every round) and relative file paths made
// absolute, since the derived spec lives elsewhere. Throws InputError naming
// the file for a spec that is not a JSON object.
nlohmann::json moreNegativesSpec(const std::filesystem::path& file, int frames);

// What a complete round directory (`projmark generate` of the spec above)
// gives the trainer: its train/bg.txt after the manifest's negatives.count
// crops (the one crop is not used), i.e. the crops centred on the frames'
// most marker-like spots (negatives.centred_crops) and then the `frames`
// whole frames. Throws InputError naming the file when the manifest or
// bg.txt is unreadable or holds fewer than `frames` images after the crops.
std::vector<std::filesystem::path> roundBackgrounds(const std::filesystem::path& roundDir,
                                                    int frames);

// Round K's generator seed: from the training seed and K only (53 bits, so
// that every JSON reader keeps it exact).
std::uint64_t moreNegativesSeed(std::uint64_t seed, int round);

}  // namespace projmark
