#include <gtest/gtest.h>

#include <memory>

#include "tape/hal/sim/can_bus.h"
#include "tape/rt/alloc_guard.h"

using namespace tape;
using hal::CanFrame;
using hal::SendResult;
using hal::SimBus;

namespace {
CanFrame frame(std::uint32_t id, std::uint8_t dlc = 8, std::uint8_t fill = 0) {
  CanFrame f;
  f.id = id;
  f.dlc = dlc;
  for (std::uint8_t i = 0; i < dlc; ++i) f.data[i] = static_cast<std::uint8_t>(fill + i);
  return f;
}
constexpr rt::Nanos kFar = 10 * rt::kSecond;
}  // namespace

TEST(SimBus, DeliversToOthersAtTheEndOfTheFrame) {
  auto bus = std::make_unique<SimBus>();
  auto* a = bus->add_node("a");
  auto* b = bus->add_node("b");
  ASSERT_EQ(a->send(frame(0x123456), 0, kFar), SendResult::Sent);
  bus->advance(100 * rt::kMicrosecond);  // the frame takes 131 us at 1 Mbit/s
  CanFrame got;
  EXPECT_FALSE(b->receive(got));
  bus->advance(131 * rt::kMicrosecond);
  ASSERT_TRUE(b->receive(got));
  EXPECT_EQ(got.id, 0x123456u);
  EXPECT_EQ(got.dlc, 8);
  EXPECT_EQ(got.data[7], 7);
  EXPECT_EQ(got.timestamp, 131 * rt::kMicrosecond);
  EXPECT_FALSE(a->receive(got)) << "a sender does not hear itself";
  EXPECT_EQ(a->stats().tx, 1u);
  EXPECT_EQ(b->stats().rx, 1u);
}

TEST(SimBus, ArbitrationByIdThenBackToBack) {
  auto bus = std::make_unique<SimBus>();
  auto* a = bus->add_node("a");
  auto* b = bus->add_node("b");
  auto* c = bus->add_node("c");
  auto* d = bus->add_node("d");
  a->send(frame(0x200), 0, kFar);
  b->send(frame(0x100), 0, kFar);
  c->send(frame(0x300), 0, kFar);
  c->send(frame(0x050), 0, kFar);  // behind 0x300 in c's FIFO: waits for it
  bus->advance(rt::kMillisecond);
  const std::uint32_t order[] = {0x100, 0x200, 0x300, 0x050};
  for (int i = 0; i < 4; ++i) {
    CanFrame got;
    ASSERT_TRUE(d->receive(got));
    EXPECT_EQ(got.id, order[i]);
    EXPECT_EQ(got.timestamp, (i + 1) * 131 * rt::kMicrosecond);
  }
}

TEST(SimBus, FiltersAndOverruns) {
  auto bus = std::make_unique<SimBus>();
  auto* a = bus->add_node("a");
  auto* b = bus->add_node("b");
  const hal::CanFilter f[] = {{0x00000A00, 0x0000FF00}};
  ASSERT_TRUE(b->set_filters(f));
  a->send(frame(0x12340A55), 0, kFar);
  a->send(frame(0x12340B55), 0, kFar);
  bus->advance(rt::kMillisecond);
  CanFrame got;
  ASSERT_TRUE(b->receive(got));
  EXPECT_EQ(got.id, 0x12340A55u);
  EXPECT_FALSE(b->receive(got));
  EXPECT_EQ(b->stats().rx_filtered, 1u);
  hal::CanFilter too_many[hal::FilterSet::kMaxFilters + 1]{};
  EXPECT_FALSE(b->set_filters(too_many));

  // 300 frames to a reader that never reads: 256 fit, 44 overrun.
  auto* c = bus->add_node("c");
  rt::Nanos t = rt::kMillisecond;
  for (int i = 0; i < 300; ++i) {
    a->send(frame(0x1), t, t + kFar);
    t += rt::kMillisecond;
    bus->advance(t);
  }
  EXPECT_EQ(c->stats().rx, 256u);
  EXPECT_EQ(c->stats().rx_overruns, 44u);
}

TEST(SimBus, TransmitQueueFullAndDeadlines) {
  auto bus = std::make_unique<SimBus>();
  auto* a = bus->add_node("a");
  bus->add_node("b");
  for (std::size_t i = 0; i < hal::SimCanBus::kTxQueue; ++i) EXPECT_EQ(a->send(frame(0x10), 0, 500 * rt::kMicrosecond), SendResult::Sent);
  EXPECT_EQ(a->send(frame(0x10), 0, kFar), SendResult::Full);
  EXPECT_EQ(a->stats().tx_full, 1u);
  bus->advance(10 * rt::kMillisecond);
  // 131 us per frame: starts at 0, 131, 262, 393 (<= 500 us) go out, the rest time out.
  EXPECT_EQ(a->stats().tx, 4u);
  EXPECT_EQ(a->stats().tx_timeouts, hal::SimCanBus::kTxQueue - 4);
  EXPECT_EQ(a->tx_pending(), 0u);
  CanFrame bad = frame(0x20000000);
  EXPECT_EQ(a->send(bad, 0, kFar), SendResult::Invalid);
}

TEST(SimBus, LossRateIsAsConfiguredAndDeterministic) {
  auto run = [](std::uint64_t seed) {
    auto bus = std::make_unique<SimBus>(seed);
    hal::SimFaults f;
    f.loss = 0.3;
    bus->set_faults(f);
    auto* a = bus->add_node("a");
    auto* b = bus->add_node("b");
    std::uint64_t got = 0, hash = 0;
    rt::Nanos t = 0;
    for (int i = 0; i < 10000; ++i) {
      a->send(frame(static_cast<std::uint32_t>(i)), t, t + kFar);
      t += 200 * rt::kMicrosecond;
      bus->advance(t);
      CanFrame g;
      while (b->receive(g)) {
        ++got;
        hash = hash * 31 + g.id;
      }
    }
    return std::pair{got, hash};
  };
  const auto r1 = run(7), r2 = run(7), r3 = run(8);
  EXPECT_EQ(r1, r2);
  EXPECT_NE(r1.second, r3.second);
  EXPECT_GT(r1.first, 6700u);
  EXPECT_LT(r1.first, 7300u);
}

TEST(SimBus, CorruptionFlipsOneDataBitNeverTheTail) {
  auto bus = std::make_unique<SimBus>(3);
  hal::SimFaults f;
  f.corrupt = 1.0;
  bus->set_faults(f);
  auto* a = bus->add_node("a");
  auto* b = bus->add_node("b");
  rt::Nanos t = 0;
  for (int i = 0; i < 200; ++i) {
    a->send(frame(0x42, 8, 0), t, t + kFar);
    t += rt::kMillisecond;
    bus->advance(t);
    CanFrame g;
    ASSERT_TRUE(b->receive(g));
    int flipped = 0;
    for (int k = 0; k < 8; ++k) flipped += __builtin_popcount(static_cast<unsigned>(g.data[k] ^ k));
    EXPECT_EQ(flipped, 1);
    EXPECT_EQ(g.data[7], 7) << "the tail byte is left alone";
  }
  EXPECT_EQ(bus->stats().corrupted, 200u);
}

TEST(SimBus, DelayAndJitterKeepFifoOrder) {
  auto bus = std::make_unique<SimBus>(5);
  hal::SimFaults f;
  f.delay = 50 * rt::kMicrosecond;
  f.jitter = 400 * rt::kMicrosecond;
  bus->set_faults(f);
  auto* a = bus->add_node("a");
  auto* b = bus->add_node("b");
  for (std::uint32_t i = 0; i < 50; ++i) a->send(frame(i + 1), 0, kFar);
  bus->advance(rt::kSecond);
  CanFrame g;
  std::uint32_t expect = 1;
  rt::Nanos last = 0;
  while (b->receive(g)) {
    EXPECT_EQ(g.id, expect++);
    EXPECT_GE(g.timestamp, last);
    last = g.timestamp;
  }
  EXPECT_EQ(expect, 51u);
  EXPECT_LE(last, 50 * 131 * rt::kMicrosecond + 450 * rt::kMicrosecond);
  EXPECT_GE(last, 50 * 131 * rt::kMicrosecond + 50 * rt::kMicrosecond);
}

TEST(SimBus, BusOffWindowThenRecovery) {
  auto bus = std::make_unique<SimBus>();
  auto* a = bus->add_node("a");
  auto* b = bus->add_node("b");
  bus->schedule_bus_off(0, rt::kSecond, 2 * rt::kSecond);
  bus->advance(rt::kSecond);
  EXPECT_EQ(a->error_state(), hal::ErrorState::BusOff);
  EXPECT_EQ(a->stats().bus_off_count, 1u);
  EXPECT_EQ(a->send(frame(0x1), rt::kSecond, kFar), SendResult::BusOff);
  b->send(frame(0x2), rt::kSecond, kFar);  // a is off the bus: it does not hear this
  bus->advance(2 * rt::kSecond);
  CanFrame g;
  EXPECT_FALSE(a->receive(g));
  bus->advance(3 * rt::kSecond);
  EXPECT_EQ(a->error_state(), hal::ErrorState::Active);
  EXPECT_EQ(a->send(frame(0x1), 3 * rt::kSecond, kFar), SendResult::Sent);
  bus->advance(3 * rt::kSecond + rt::kMillisecond);
  EXPECT_TRUE(b->receive(g));
  EXPECT_EQ(a->stats().bus_off_count, 1u);
  bus->set_error_state(1, hal::ErrorState::Passive);
  EXPECT_EQ(b->error_state(), hal::ErrorState::Passive);
}

TEST(SimBus, QueuedFramesOfABusOffNodeAgeOut) {
  auto bus = std::make_unique<SimBus>();
  auto* a = bus->add_node("a");
  auto* b = bus->add_node("b");
  bus->schedule_bus_off(0, 10 * rt::kMillisecond, rt::kSecond);
  const rt::Nanos t0 = 9 * rt::kMillisecond;
  for (int i = 0; i < 20; ++i) a->send(frame(0x1), t0, t0 + 200 * rt::kMillisecond);
  bus->advance(2 * rt::kSecond);
  // 131 us each from 9 ms: 8 frames start before 10 ms, the other 12 wait out the window and die.
  EXPECT_EQ(a->stats().tx, 8u);
  EXPECT_EQ(a->stats().tx_timeouts, 12u);
  EXPECT_EQ(b->stats().rx, 8u) << "a frame that started before the window completes";
}

TEST(SimBus, BabblerStarvesLowerPriorityTraffic) {
  auto bus = std::make_unique<SimBus>();
  hal::SimFaults f;
  f.babble_load = 1.0;
  f.babble_at = 0;
  f.babble_for = rt::kSecond;
  bus->set_faults(f);
  auto* a = bus->add_node("a");
  auto* b = bus->add_node("b");
  rt::Nanos t = 0;
  for (int i = 0; i < 100; ++i) {  // until 990 ms
    a->send(frame(0x10000A), t, t + 20 * rt::kMillisecond);
    bus->advance(t);
    a->poll(t);
    t += 10 * rt::kMillisecond;
  }
  t -= 10 * rt::kMillisecond;
  EXPECT_EQ(a->stats().tx, 0u) << "a babbler at full load wins every arbitration";
  bus->advance(t + 20 * rt::kMillisecond);  // the babbler stops at 1 s: the frame queued at 990 ms makes it
  EXPECT_GT(a->stats().tx_timeouts, 90u);
  EXPECT_GT(bus->stats().babble_frames, 7000u);
  std::uint64_t babble = 0;
  CanFrame g;
  while (b->receive(g)) babble += g.id == f.babble_id;
  EXPECT_GT(babble, 200u);
  // After the window the bus is free again.
  a->send(frame(0x10000A), 2 * rt::kSecond, 3 * rt::kSecond);
  bus->advance(2 * rt::kSecond + rt::kMillisecond);
  EXPECT_EQ(a->stats().tx, 2u);
}

TEST(SimBus, LongRunWithFaultsDoesNotAllocate) {
  auto bus = std::make_unique<SimBus>(11);
  hal::SimFaults f;
  f.loss = 0.2;
  f.corrupt = 0.05;
  f.jitter = 100 * rt::kMicrosecond;
  f.babble_load = 0.5;
  f.babble_at = 2 * rt::kSecond;
  f.babble_for = rt::kSecond;
  bus->set_faults(f);
  auto* a = bus->add_node("a");
  auto* b = bus->add_node("b");
  auto* c = bus->add_node("c");
  bus->schedule_bus_off(2, 5 * rt::kSecond, rt::kSecond);
  rt::AllocGuard guard;
  std::uint64_t rx = 0;
  for (rt::Nanos t = 0; t < 20 * rt::kSecond; t += rt::kMillisecond) {
    a->send(frame(0x100 + static_cast<std::uint32_t>(t % 7)), t, t + 50 * rt::kMillisecond);
    c->send(frame(0x300), t, t + 50 * rt::kMillisecond);
    bus->advance(t);
    a->poll(t);
    c->poll(t);
    CanFrame g;
    while (b->receive(g)) ++rx;
    while (a->receive(g)) ++rx;
    while (c->receive(g)) ++rx;
  }
  EXPECT_EQ(guard.allocations(), 0u) << guard.describe();
  EXPECT_GT(rx, 20000u);
  EXPECT_EQ(c->stats().bus_off_count, 1u);
}
