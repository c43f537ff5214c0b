// Paths into ../shared (the paper's data, worlds and TSPLIB instances), which tests read in place.
#pragma once

#include <string>

namespace tape::test {
inline std::string shared_path(const std::string& rel) { return std::string(TAPE_SHARED_DIR) + "/" + rel; }
}  // namespace tape::test
