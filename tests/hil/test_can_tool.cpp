// `tape can decode` / `tape can encode` as library calls: every type round-trips, every kind of bad
// input is reported on its own line, nothing is dropped silently.
#include <gtest/gtest.h>

#include <sstream>
#include <string>
#include <vector>

#include "tape/hil/can_tool.h"

using namespace tape;
using hil::Json;

namespace {
std::vector<Json> decode(const std::string& log, hil::DecodeSummary* sum = nullptr) {
  std::istringstream in(log);
  std::ostringstream out;
  const auto s = hil::decode_candump(in, out);
  if (sum) *sum = s;
  std::vector<Json> v;
  std::istringstream lines(out.str());
  std::string l;
  while (std::getline(lines, l)) v.push_back(Json::parse(l));
  return v;
}
std::string encode(hil::EncodeRequest r) {
  std::vector<std::string> lines;
  std::string err;
  EXPECT_TRUE(hil::encode_transfer(r, lines, err)) << err;
  std::string s;
  for (auto& l : lines) s += l + "\n";
  return s;
}
}  // namespace

TEST(CanTool, EveryTypeRoundTrips) {
  struct Case {
    const char* type;
    const char* fields;
  };
  const Case cases[] = {
      {"uavcan.protocol.NodeStatus", R"({"uptime_sec":4000000000,"health":3,"mode":7,"sub_mode":7,"vendor_specific_status_code":65535})"},
      {"uavcan.equipment.esc.RawCommand", R"({"cmd":[8191,-8192,0,1,-1,100,200,300,400,500,600,700,800,900,1000,1100,1200,1300,1400,1500]})"},
      {"uavcan.equipment.esc.RawCommand", R"({"cmd":[]})"},
      {"uavcan.equipment.esc.Status", R"({"error_count":7,"voltage":65504.0,"current":-0.0999755859375,"temperature":5.960464477539063e-08,"rpm":131071,"power_rating_pct":127,"esc_index":31})"},
      {"uavcan.equipment.actuator.ArrayCommand", R"({"commands":[{"actuator_id":0,"command_type":3,"command_value":-1.5},{"actuator_id":255,"command_type":2,"command_value":12.25}]})"},
      {"uavcan.equipment.actuator.Status", R"({"actuator_id":3,"position":100.5,"force":-2.0,"speed":0.0,"power_rating_pct":0})"},
  };
  std::uint8_t tid = 0;
  for (const Case& c : cases) {
    hil::EncodeRequest r;
    r.type = c.type;
    r.source = 42;
    r.priority = 24;
    r.transfer_id = tid++;
    r.timestamp = 1700000000.25;
    r.fields = Json::parse(c.fields);
    hil::DecodeSummary sum;
    const auto out = decode(encode(r), &sum);
    ASSERT_EQ(out.size(), 1u) << c.type;
    EXPECT_EQ(sum.errors, 0u);
    EXPECT_EQ(out[0]["type"], c.type);
    EXPECT_EQ(out[0]["source"], 42);
    EXPECT_EQ(out[0]["priority"], 24);
    EXPECT_EQ(out[0]["transfer_id"], r.transfer_id);
    EXPECT_DOUBLE_EQ(out[0]["timestamp"].get<double>(), 1700000000.25);
    EXPECT_EQ(out[0]["fields"], r.fields) << out[0].dump();
  }
}

TEST(CanTool, ShortNamesAndDefaults) {
  hil::EncodeRequest r;
  r.type = "actuator.Status";
  r.source = 20;
  const auto out = decode(encode(r));
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0]["fields"]["power_rating_pct"], 127) << "unknown, by default";
  std::vector<std::string> lines;
  std::string err;
  r.type = "Status";
  EXPECT_FALSE(hil::encode_transfer(r, lines, err));
  EXPECT_EQ(err.rfind("can encode: unknown type 'Status'", 0), 0u) << err;
}

TEST(CanTool, EncodeRefusesBadFieldsWithOneLine) {
  const char* bad[][3] = {
      {"esc.Status", R"({"voltage":70000})", "can encode: uavcan.equipment.esc.Status: field voltage: 70000 is beyond float16"},
      {"esc.Status", R"({"rpm":1.5})", "can encode: uavcan.equipment.esc.Status: field rpm: 1.5 is not an integer"},
      {"esc.Status", R"({"rpm":200000})", "can encode: uavcan.equipment.esc.Status: field rpm: 200000 is out of range"},
      {"esc.RawCommand", R"({"cmd":[0,9000]})", "can encode: uavcan.equipment.esc.RawCommand: field cmd[1]: 9000 is out of range"},
      {"esc.RawCommand", R"({"cmd":5})", "can encode: uavcan.equipment.esc.RawCommand: field cmd: a list"},
      {"actuator.ArrayCommand", R"({"commands":[{"actuator_id":1,"speed":3}]})", "can encode: uavcan.equipment.actuator.ArrayCommand: field commands[0]: unknown member 'speed'"},
      {"actuator.ArrayCommand", R"({"commands":[1]})", "can encode: uavcan.equipment.actuator.ArrayCommand: field commands[0]: not an object"},
      {"NodeStatus", R"({"mode":"x"})", "can encode: uavcan.protocol.NodeStatus: field mode: \"x\" is not an integer"},
  };
  for (auto& b : bad) {
    hil::EncodeRequest r;
    r.type = b[0];
    r.source = 5;
    r.fields = Json::parse(b[1]);
    std::vector<std::string> lines;
    std::string err;
    EXPECT_FALSE(hil::encode_transfer(r, lines, err)) << b[1];
    EXPECT_EQ(err.rfind(b[2], 0), 0u) << err;
    EXPECT_EQ(err.find('\n'), std::string::npos);
    EXPECT_TRUE(lines.empty()) << "no half-written output";
  }
}

TEST(CanTool, DecodeReportsEveryProblemOnItsOwnLine) {
  hil::EncodeRequest r;
  r.type = "esc.Status";
  r.source = 30;
  r.transfer_id = 5;
  r.timestamp = 10.0;
  r.fields = Json::parse(R"({"voltage":22.5})");
  std::vector<std::string> ok3;
  std::string err;
  ASSERT_TRUE(hil::encode_transfer(r, ok3, err));
  ASSERT_EQ(ok3.size(), 3u);
  std::string corrupt = ok3[1];
  corrupt[corrupt.size() - 5] = corrupt[corrupt.size() - 5] == '0' ? '1' : '0';  // a payload nibble
  const std::string log =
      "(10.0) vcan0 0804060A#00000000000000C0\n"     // 1 ok RawCommand
      "this is not a frame\n"                        // 2 malformed
      + ok3[0] + "\n" + corrupt + "\n" + ok3[2] + "\n"  // 3-5 bad CRC (reported at 5, first_line 3)
      "(10.1) vcan0 0804060A#00000000000000C0\n"     // 6 duplicate transfer ID
      "(10.2) vcan0 00FFFF0A#00C0\n"                 // 7 unknown type 65535
      "(10.2) vcan0 0801008A#00C0\n"                 // 8 service frame
      "(10.2) vcan0 0804060A#\n"                     // 9 empty frame
      "(10.2) vcan0 123#00\n"                        // 10 standard ID
      "(10.3) vcan0 10040A1F#00000000000080\n"       // 11 a start with no end…
      "(10.3) vcan0 0801550A#0000C1\n"               // 12 NodeStatus of 2 bytes: does not decode
      + ok3[0] + "\n";                               // 13 … and another start at EOF
  hil::DecodeSummary sum;
  const auto out = decode(log, &sum);
  std::string all;
  for (auto& j : out) all += j.dump() + "\n";
  ASSERT_EQ(out.size(), 11u) << all;
  EXPECT_EQ(out[0]["type"], "uavcan.equipment.esc.RawCommand");
  EXPECT_EQ(out[1]["line"], 2);
  EXPECT_EQ(out[1]["error"].get<std::string>().rfind("malformed line", 0), 0u);
  EXPECT_EQ(out[2]["error"], "bad transfer CRC");
  EXPECT_EQ(out[2]["line"], 5);
  EXPECT_EQ(out[2]["first_line"], 3);
  EXPECT_EQ(out[3]["error"], "unexpected transfer ID");
  EXPECT_EQ(out[3]["line"], 6);
  EXPECT_EQ(out[4]["error"], "unknown data type");
  EXPECT_EQ(out[4]["type_id"], 65535);
  EXPECT_EQ(out[5]["error"], "service frame (not handled)");
  EXPECT_EQ(out[6]["error"], "empty frame (no tail byte)");
  EXPECT_EQ(out[7]["line"], 10);
  EXPECT_NE(out[7]["error"].get<std::string>().find("standard 11-bit ID"), std::string::npos);
  EXPECT_EQ(out[8]["line"], 12);
  EXPECT_NE(out[8]["error"].get<std::string>().find("does not decode as uavcan.protocol.NodeStatus"), std::string::npos);
  // The start at line 11 never ended: reported when the next transfer of a type … or at EOF.
  EXPECT_EQ(out[9]["error"], "incomplete transfer at the end of the input");
  EXPECT_EQ(out[10]["error"], "incomplete transfer at the end of the input");
  EXPECT_EQ(sum.lines, 13u);
  EXPECT_EQ(sum.transfers, 1u);
  EXPECT_EQ(sum.errors, 10u);
  for (auto& j : out)
    if (j.contains("error")) {
      EXPECT_FALSE(j.contains("fields")) << "an error is never a valid transfer";
    }
}

TEST(CanTool, InterleavedMultiFrameTransfersFromSeveralNodes) {
  std::vector<std::vector<std::string>> per;
  for (int n = 0; n < 4; ++n) {
    hil::EncodeRequest r;
    r.type = "esc.Status";
    r.source = 30 + n;
    r.transfer_id = n;
    r.fields = Json::parse(R"({"rpm":)" + std::to_string(1000 * n) + R"(,"esc_index":)" + std::to_string(n) + "}");
    std::vector<std::string> lines;
    std::string err;
    ASSERT_TRUE(hil::encode_transfer(r, lines, err));
    per.push_back(lines);
  }
  std::string log;
  for (std::size_t k = 0; k < 3; ++k)
    for (auto& p : per) log += p[k] + "\n";
  hil::DecodeSummary sum;
  const auto out = decode(log, &sum);
  ASSERT_EQ(out.size(), 4u);
  for (int n = 0; n < 4; ++n) {
    EXPECT_EQ(out[n]["source"], 30 + n);
    EXPECT_EQ(out[n]["fields"]["rpm"], 1000 * n);
    EXPECT_EQ(out[n]["line"], n + 1) << "the first frame's line";
  }
  EXPECT_EQ(sum.errors, 0u);
}

TEST(CanTool, AbandonedTransfersAreReported) {
  hil::EncodeRequest r;
  r.type = "esc.Status";
  r.source = 30;
  std::vector<std::string> a, b;
  std::string err;
  ASSERT_TRUE(hil::encode_transfer(r, a, err));
  r.transfer_id = 1;
  r.timestamp = 5.0;
  ASSERT_TRUE(hil::encode_transfer(r, b, err));
  // a's first frame, then 5 s later the whole of b: a timed out (1 s).
  const auto out = decode(a[0] + "\n" + b[0] + "\n" + b[1] + "\n" + b[2] + "\n");
  ASSERT_EQ(out.size(), 2u);
  EXPECT_EQ(out[0]["error"].get<std::string>().rfind("incomplete transfer", 0), 0u) << out[0].dump();
  EXPECT_EQ(out[0]["line"], 1);
  EXPECT_EQ(out[1]["transfer_id"], 1);
}
