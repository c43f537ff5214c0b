// The desk side of the DroneCAN stack: `tape can decode` (candump -L logs → one JSON object per
// line for each completed transfer, and one error object per frame or transfer that did not make
// it) and `tape can encode` (a transfer → candump -L lines, for hand-made logs replayed with
// canplayer). Heap and iostreams are fine here; the frame parsing and reassembly underneath are the
// flight code's (fi::dronecan).
#pragma once

#include <nlohmann/json.hpp>

#include <cstdint>
#include <iosfwd>
#include <string>
#include <vector>

#include "tape/fi/dronecan/codec.h"

namespace tape::hil {

using Json = nlohmann::ordered_json;  // keys in the order written: type, source, … fields

struct DecodeSummary {
  std::uint64_t lines = 0;
  std::uint64_t frames = 0;       // lines that parsed as frames
  std::uint64_t transfers = 0;    // completed and decoded
  std::uint64_t errors = 0;       // error objects written
};

// Reads candump -L lines from `in` and writes JSON lines to `out`:
//   {"type": "<full DSDL name>", "source": N, "transfer_id": N, "priority": N, "timestamp": S,
//    "line": N, "fields": {…}}
//   {"error": "…", "line": N, …}   (malformed line, rejected frame, payload that does not decode,
//                                  transfer abandoned or incomplete at the end of the input)
DecodeSummary decode_candump(std::istream& in, std::ostream& out);

// The fields of a payload as DRONECAN.md names them; false if the payload does not decode.
bool fields_to_json(const fi::dronecan::DataType& type, const std::uint8_t* payload, std::size_t len,
                    Json& out);

struct EncodeRequest {
  std::string type;               // full DSDL name or a unique suffix (NodeStatus, esc.Status, …)
  int source = 0;                 // 1..127
  int priority = 16;              // 0..31
  int transfer_id = 0;            // 0..31
  std::string iface = "vcan0";
  double timestamp = 0.0;         // s
  Json fields = Json::object();  // missing fields are 0 (power_rating_pct: 127 for actuator.Status)
};
// The transfer as candump -L lines, or false and one line in `err` naming the field.
bool encode_transfer(const EncodeRequest& req, std::vector<std::string>& lines, std::string& err);

}  // namespace tape::hil
