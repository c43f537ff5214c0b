// Backend-independent parts of the CanBus interface.
#include "tape/hal/can_bus.h"

namespace tape::hal {

const char* to_string(ErrorState s) {
  switch (s) {
    case ErrorState::Active: return "active";
    case ErrorState::Warning: return "warning";
    case ErrorState::Passive: return "passive";
    case ErrorState::BusOff: return "bus-off";
  }
  return "?";
}

}  // namespace tape::hal
