#include "commands.h"

#include <cerrno>
#include <cstdlib>
#include <string>

namespace tape::hil {

const CLI::Validator& seed_check() {
  static const CLI::Validator v(
      [](std::string& s) -> std::string {
        bool digits = !s.empty() && s.size() <= 20;
        for (char c : s) digits = digits && c >= '0' && c <= '9';
        errno = 0;
        if (digits) std::strtoull(s.c_str(), nullptr, 10);
        if (!digits || errno == ERANGE) return "'" + s + "' is not a seed (an integer in 0..18446744073709551615)";
        return {};
      },
      "SEED");
  return v;
}

}  // namespace tape::hil
