// The four exposure classes of a labelled marker (paper Sect. 3.2, Fig. 9):
// the generator assigns them (generator/labels.h), COCO files carry them as
// annotation attribute "exposure", and eval scores per class.
#pragma once

#include <string_view>

#include "core/enum_names.h"

namespace projmark {

enum class ExposureClass { Underexposed, Normal, Overexposed, Excluded };

// clang-format off
inline constexpr EnumNames<ExposureClass, 4> kExposureClassNames{"exposure class", {{
    {ExposureClass::Underexposed, "underexposed"},
    {ExposureClass::Normal,       "normal"},
    {ExposureClass::Overexposed,  "overexposed"},
    {ExposureClass::Excluded,     "excluded"},  // counts neither way (COCO's iscrowd)
}}};
// clang-format on

// The three classes that count in the metrics, in the paper's order (Fig. 9).
inline constexpr ExposureClass kScoredExposureClasses[] = {
    ExposureClass::Underexposed, ExposureClass::Normal, ExposureClass::Overexposed};

inline const char* exposureClassName(ExposureClass c) {
  return kExposureClassNames.name(c);
}

// Throws InputError "FILE: PATH: unknown exposure class ..." naming the four.
inline ExposureClass parseExposureClass(std::string_view name, std::string_view file = {},
                                        std::string_view path = {}) {
  return kExposureClassNames.parse(name, file, path);
}

}  // namespace projmark
