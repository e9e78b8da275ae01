#include "wiiarm/output_kinds.h"

#include <cstring>

namespace wiiarm {

const char* outputKindName(OutputKind k) { return outputEncoder(k).name; }

bool parseOutputKind(const char* name, OutputKind* out) {
  if (name == nullptr || out == nullptr) return false;
  for (const OutputEncoder& e : kOutputEncoders) {
    if (std::strcmp(name, e.name) == 0) {
      *out = e.kind;
      return true;
    }
  }
  return false;
}

}  // namespace wiiarm
