// CPU time per 1000 received CAN frames on the flight side, against a heap-based baseline in the
// same run (DESIGN.md §8: ratios, not absolute times):
//   build/release/tests/bench/bench_can [--benchmark_min_time=0.5]
// Traffic: the rig's mix (per round: one 2-frame actuator.Status, four 3-frame esc.Status, five
// single-frame NodeStatus), 32 rounds = 608 frames, transfer IDs wrapping cleanly so that the
// stream can be replayed forever with shifted timestamps.
//  - BM_Reassembler: fi::dronecan::Reassembler::accept + payload decode (the transport alone);
//  - BM_CanNode: the whole receive path of fi::CanNode::step (bus receive, reassembly, decode,
//    dispatch, drivers, health) fed from a replay bus, 19 frames per 1 ms step;
//  - BM_HeapBaseline: the same reassembly (toggle, TID, CRC) with std::map<key, std::vector>,
//    allocating per transfer, as a straightforward desktop implementation would, with the same
//    payload decode.
#include <benchmark/benchmark.h>

#include <cstdio>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "tape/fi/can_node.h"
#include "tape/fi/dronecan/codec.h"
#include "tape/fi/dronecan/transport.h"

namespace {

using namespace tape;
using namespace tape::fi::dronecan;

constexpr int kRounds = 32;
constexpr rt::Nanos kRound = rt::kMillisecond;

std::vector<hal::CanFrame> make_traffic() {
  std::vector<hal::CanFrame> v;
  hal::CanFrame fr[8];
  auto add = [&](const DataType& t, std::uint8_t src, std::uint8_t tid, const std::uint8_t* p, std::size_t n,
                 rt::Nanos ts) {
    const std::size_t k = Transmitter::make_frames(message_id(16, t.id, src), t.signature, tid, p, n, fr);
    for (std::size_t i = 0; i < k; ++i) {
      fr[i].timestamp = ts;
      v.push_back(fr[i]);
    }
  };
  for (int r = 0; r < kRounds; ++r) {
    const auto tid = static_cast<std::uint8_t>(r);
    const rt::Nanos ts = r * kRound;
    std::uint8_t b[16];
    std::size_t n;
    encode(ActuatorStatus{0, 10.0f + 0.01f * r, 5.0f, 0.1f, 127}, b, sizeof b, n);
    add(kActuatorStatusType, 20, tid, b, n, ts);
    for (std::uint8_t e = 0; e < 4; ++e) {
      encode(EscStatus{3, 22.0f, 8.0f, 310.0f, 6000, 20, e}, b, sizeof b, n);
      add(kEscStatusType, static_cast<std::uint8_t>(30 + e), tid, b, n, ts);
    }
    for (std::uint8_t s : {20, 30, 31, 32, 33}) {
      encode(NodeStatus{static_cast<std::uint32_t>(r), 0, 0, 0, 0}, b, sizeof b, n);
      add(kNodeStatusType, s, tid, b, n, ts);
    }
  }
  return v;
}
const std::vector<hal::CanFrame>& traffic() {
  static const std::vector<hal::CanFrame> t = make_traffic();
  return t;
}

void BM_Reassembler(benchmark::State& s) {
  const auto& tr = traffic();
  Reassembler rx;
  rt::Nanos shift = 0;
  std::uint64_t sum = 0;
  for (auto _ : s) {
    for (hal::CanFrame f : tr) {
      f.timestamp += shift;
      RxTransfer t;
      if (rx.accept(f, t) != RxStatus::Complete) continue;
      if (t.type == &kEscStatusType) {
        EscStatus m;
        sum += decode(t.payload, t.len, m);
      } else if (t.type == &kActuatorStatusType) {
        ActuatorStatus m;
        sum += decode(t.payload, t.len, m);
      } else {
        NodeStatus m;
        sum += decode(t.payload, t.len, m);
      }
    }
    shift += kRounds * kRound;
  }
  benchmark::DoNotOptimize(sum);
  if (rx.stats().frame_errors() != 0) s.SkipWithError("frames were rejected: the traffic is wrong");
  s.SetItemsProcessed(s.iterations() * static_cast<std::int64_t>(tr.size()));
}
BENCHMARK(BM_Reassembler);

// A bus that hands out the replayed traffic, one round per step.
class ReplayBus final : public hal::CanBus {
 public:
  hal::SendResult send(const hal::CanFrame&, rt::Nanos, rt::Nanos) override { return hal::SendResult::Sent; }
  bool receive(hal::CanFrame& out) override {
    if (pos_ >= end_) return false;
    out = traffic()[pos_++];
    out.timestamp += shift_;
    return true;
  }
  void poll(rt::Nanos) override {}
  bool set_filters(std::span<const hal::CanFilter>) override { return true; }
  hal::ErrorState error_state() const override { return hal::ErrorState::Active; }
  hal::CanStats stats() const override { return {}; }
  std::size_t tx_pending() const override { return 0; }
  void load_round(int r, rt::Nanos shift) {
    pos_ = static_cast<std::size_t>(r) * 19;
    end_ = pos_ + 19;
    shift_ = shift;
  }

 private:
  std::size_t pos_ = 0, end_ = 0;
  rt::Nanos shift_ = 0;
};

void BM_CanNode(benchmark::State& s) {
  ReplayBus bus;
  tape::fi::CanNodeConfig cfg;
  auto node = std::make_unique<tape::fi::CanNode>(bus, cfg);
  rt::Nanos shift = 0;
  for (auto _ : s) {
    for (int r = 0; r < kRounds; ++r) {
      bus.load_round(r, shift);
      node->step(shift + r * kRound, 10.0);
    }
    shift += kRounds * kRound;
  }
  if (node->rx_stats().frame_errors() != 0) s.SkipWithError("frames were rejected");
  s.SetItemsProcessed(s.iterations() * static_cast<std::int64_t>(traffic().size()));
}
BENCHMARK(BM_CanNode);

// The baseline: the same checks, heap containers.
class HeapReassembler {
 public:
  bool accept(const hal::CanFrame& f, std::vector<std::uint8_t>& out) {
    if (f.dlc == 0) return false;
    const Tail t = parse_tail(f.data[f.dlc - 1]);
    const CanId id = parse_id(f.id);
    const DataType* type = find_message_type(id.type_id);
    if (!type) return false;
    const std::string key = std::to_string(id.source) + "/" + std::to_string(id.type_id);
    Session& s = sessions_[key];
    if (t.start && t.end) {
      out.assign(f.data, f.data + f.dlc - 1);
      return true;
    }
    if (t.start) {
      s.buf.assign(f.data + 2, f.data + f.dlc - 1);
      s.crc = static_cast<std::uint16_t>(f.data[0] | f.data[1] << 8);
      s.tid = t.transfer_id;
      s.toggle = true;
      s.active = true;
      return false;
    }
    if (!s.active || t.transfer_id != s.tid || t.toggle != s.toggle) return false;
    s.buf.insert(s.buf.end(), f.data, f.data + f.dlc - 1);
    s.toggle = !s.toggle;
    if (!t.end) return false;
    s.active = false;
    if (crc_add(crc_seed(type->signature), s.buf.data(), s.buf.size()) != s.crc) return false;
    out = s.buf;
    return true;
  }

 private:
  struct Session {
    std::vector<std::uint8_t> buf;
    std::uint16_t crc = 0;
    std::uint8_t tid = 0;
    bool toggle = false, active = false;
  };
  std::map<std::string, Session> sessions_;
};

void BM_HeapBaseline(benchmark::State& s) {
  const auto& tr = traffic();
  HeapReassembler rx;
  std::uint64_t n = 0;
  for (auto _ : s) {
    for (const hal::CanFrame& f : tr) {
      std::vector<std::uint8_t> out;
      if (!rx.accept(f, out)) continue;
      // The same decode as BM_Reassembler, so the ratio compares the reassembly.
      const CanId id = parse_id(f.id);
      if (id.type_id == kEscStatusType.id) {
        EscStatus m;
        n += decode(out.data(), out.size(), m);
      } else if (id.type_id == kActuatorStatusType.id) {
        ActuatorStatus m;
        n += decode(out.data(), out.size(), m);
      } else {
        NodeStatus m;
        n += decode(out.data(), out.size(), m);
      }
    }
  }
  benchmark::DoNotOptimize(n);
  s.SetItemsProcessed(s.iterations() * static_cast<std::int64_t>(tr.size()));
}
BENCHMARK(BM_HeapBaseline);

class Reporter : public benchmark::ConsoleReporter {
 public:
  void ReportRuns(const std::vector<Run>& runs) override {
    for (const Run& r : runs) {
      auto it = r.counters.find("items_per_second");
      if (it != r.counters.end()) rate[r.benchmark_name()] = it->second.value;
    }
    ConsoleReporter::ReportRuns(runs);
  }
  std::map<std::string, double> rate;
};

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  Reporter rep;
  benchmark::RunSpecifiedBenchmarks(&rep);
  for (const auto& [name, r] : rep.rate)
    if (r > 0) std::printf("%-18s CPU time per 1000 received frames: %8.2f us\n", name.c_str(), 1e9 / r);
  auto a = rep.rate.find("BM_Reassembler"), b = rep.rate.find("BM_HeapBaseline");
  if (a != rep.rate.end() && b != rep.rate.end() && b->second > 0)
    std::printf("ratio BM_Reassembler / BM_HeapBaseline = %.2fx (frames per second)\n", a->second / b->second);
  return 0;
}
