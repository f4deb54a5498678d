#include "core/opencv_xml.h"

namespace projmark {

std::string openCvXmlProblem(std::string_view text) {
  if (const auto nul = text.find('\0'); nul != std::string_view::npos)
    return "not an OpenCV XML file (a NUL byte at offset " + std::to_string(nul) + ")";
  for (std::size_t at = text.find('\r'); at != std::string_view::npos; at = text.find('\r', at + 1))
    if (at + 1 == text.size() || text[at + 1] != '\n')
      return "not an OpenCV XML file (a carriage return without a line feed at offset " +
             std::to_string(at) +
             "; OpenCV's parser reads such a line only up to it: give the "
             "file LF or CR LF line ends)";
  const auto last = text.find_last_not_of(" \t\r\n");
  if (last == std::string_view::npos || text[last] != '>')
    return "not an OpenCV XML file (truncated: it does not end with '>')";
  return "";
}

}  // namespace projmark
