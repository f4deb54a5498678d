#include "core/error.h"

namespace projmark {

void throwInputError(std::string_view file, std::string_view path, std::string_view what) {
  std::string msg;
  if (!file.empty()) msg.append(file).append(": ");
  if (!path.empty()) msg.append(path).append(": ");
  msg.append(what);
  throw InputError(msg);
}

}  // namespace projmark
