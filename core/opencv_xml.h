// OpenCV XML text, checked before cv::FileStorage or cv::CascadeClassifier
// parses it.
//
// Why: OpenCV 4.6's XML parser dereferences a null pointer when, while it
// skips the spaces after an attribute's '=', it runs out of lines. The text
// may end right there (fuzz/regressions/cascade_xml/truncated_attribute*.xml);
// a NUL byte ends its text early the same way (nul_after_attribute.xml); and
// a carriage return not followed by a line feed ends the parser's line, so
// the rest of that line is never read and, on the last line, nothing follows
// (carriage_returns_after_attribute.xml). The trainer's readers
// (trainer/cascade.cpp) and the detector (eval/detector.cpp) refuse such
// text with its file named, instead of crashing in OpenCV.
#pragma once

#include <string>
#include <string_view>

namespace projmark {

// What makes `text` unsafe to hand to OpenCV's XML parser, or "" when
// nothing does: a NUL byte, a carriage return without a line feed after it
// (CR LF line ends are fine), or a last non-space character other than '>'
// (a complete XML text ends with a tag).
std::string openCvXmlProblem(std::string_view text);

}  // namespace projmark
