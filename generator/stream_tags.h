// Tags of a dataset item's random streams: different streams of one item
// never share a key. Part of the dataset format (same spec and seed, same
// bytes), so never renumbered.
#pragma once

#include <cstdint>

namespace projmark {

inline constexpr std::uint64_t kTagFrame = 0x4652414D45ull;     // "FRAME"
inline constexpr std::uint64_t kTagPose = 0x504F5345ull;        // "POSE"
inline constexpr std::uint64_t kTagRender = 0x52454E44ull;      // "REND"
inline constexpr std::uint64_t kTagSensor = 0x53454E53ull;      // "SENS"
inline constexpr std::uint64_t kTagProbe = 0x50524F42ull;       // "PROB"
inline constexpr std::uint64_t kTagRotation = 0x524F54ull;      // "ROT"
inline constexpr std::uint64_t kTagLit = 0x4C4954ull;           // "LIT"
inline constexpr std::uint64_t kTagGrid = 0x47524944ull;        // "GRID"
inline constexpr std::uint64_t kTagSpot = 0x53504F54ull;        // "SPOT"
inline constexpr std::uint64_t kTagFixedPattern = 0x46504Eull;  // "FPN"
inline constexpr std::uint64_t kTagClutter = 0x434C5554ull;     // "CLUT"
inline constexpr std::uint64_t kTagLevel = 0x4C45564Cull;       // "LEVL"
inline constexpr std::uint64_t kTagCell = 0x43454C4Cull;        // "CELL"
inline constexpr std::uint64_t kTagObjects = 0x4F424A53ull;     // "OBJS"
inline constexpr std::uint64_t kTagPart = 0x50415254ull;        // "PART"
inline constexpr std::uint64_t kTagSize = 0x53495A45ull;        // "SIZE"

}  // namespace projmark
