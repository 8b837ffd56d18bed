// Executive benchmarks (docs/executive.md, "Figures"):
//   ring/*     push+pop across two threads: SpscRing (spinning, or yielding when full/empty)
//              vs std::mutex + std::deque
//   ring_one_thread/*  the same operations on one thread (their cost without contention)
//   latency/*  one-way latency between two threads (half a ping-pong round trip), p50/p99
//   scheduler  the executive's overhead per job under the sim clock (empty jobs)
#include <benchmark/benchmark.h>
#include <time.h>

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <deque>
#include <mutex>
#include <thread>
#include <vector>

#include "executive/scheduler.hpp"
#include "executive/spsc_ring.hpp"

namespace {

using kestrel::SpscRing;

constexpr std::uint64_t kItemsPerIteration = 1 << 20;

std::int64_t now_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

// ---- throughput: a producer thread pushes, the benchmark thread pops ----
void BM_SpscRingTwoThreads(benchmark::State& state) {
  SpscRing<std::uint64_t> ring(static_cast<std::size_t>(state.range(0)));
  std::uint64_t checksum = 0;
  for (auto _ : state) {
    std::thread producer([&] {
      for (std::uint64_t i = 0; i < kItemsPerIteration; ++i)
        while (!ring.try_push(i)) {}
    });
    std::uint64_t received = 0, v = 0;
    while (received < kItemsPerIteration)
      if (ring.try_pop(v)) {
        checksum += v;
        ++received;
      }
    producer.join();
  }
  benchmark::DoNotOptimize(checksum);
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * kItemsPerIteration));
}
BENCHMARK(BM_SpscRingTwoThreads)
    ->Name("ring/spsc")
    ->Arg(1024)
    ->Arg(65536)
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);

void BM_MutexDequeTwoThreads(benchmark::State& state) {
  std::mutex mutex;
  std::deque<std::uint64_t> queue;
  const std::size_t capacity = static_cast<std::size_t>(state.range(0));
  std::uint64_t checksum = 0;
  for (auto _ : state) {
    std::thread producer([&] {
      for (std::uint64_t i = 0; i < kItemsPerIteration;) {
        std::lock_guard<std::mutex> lock(mutex);
        if (queue.size() < capacity) {
          queue.push_back(i);
          ++i;
        }
      }
    });
    std::uint64_t received = 0;
    while (received < kItemsPerIteration) {
      std::lock_guard<std::mutex> lock(mutex);
      if (!queue.empty()) {
        checksum += queue.front();
        queue.pop_front();
        ++received;
      }
    }
    producer.join();
  }
  benchmark::DoNotOptimize(checksum);
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * kItemsPerIteration));
}
BENCHMARK(BM_MutexDequeTwoThreads)
    ->Name("ring/mutex_deque")
    ->Arg(1024)
    ->Arg(65536)
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);

// The same, but a side that finds the ring full/empty yields its core (what a consumer
// sharing cores with other work does; on an oversubscribed machine it lets the other side run).
void BM_SpscRingTwoThreadsYield(benchmark::State& state) {
  SpscRing<std::uint64_t> ring(static_cast<std::size_t>(state.range(0)));
  std::uint64_t checksum = 0;
  for (auto _ : state) {
    std::thread producer([&] {
      for (std::uint64_t i = 0; i < kItemsPerIteration; ++i)
        while (!ring.try_push(i)) std::this_thread::yield();
    });
    std::uint64_t received = 0, v = 0;
    while (received < kItemsPerIteration) {
      if (ring.try_pop(v)) {
        checksum += v;
        ++received;
      } else {
        std::this_thread::yield();
      }
    }
    producer.join();
  }
  benchmark::DoNotOptimize(checksum);
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * kItemsPerIteration));
}
BENCHMARK(BM_SpscRingTwoThreadsYield)
    ->Name("ring/spsc_yield")
    ->Arg(1024)
    ->Arg(65536)
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);

void BM_MutexDequeTwoThreadsYield(benchmark::State& state) {
  std::mutex mutex;
  std::deque<std::uint64_t> queue;
  const std::size_t capacity = static_cast<std::size_t>(state.range(0));
  std::uint64_t checksum = 0;
  for (auto _ : state) {
    std::thread producer([&] {
      for (std::uint64_t i = 0; i < kItemsPerIteration;) {
        bool pushed = false;
        {
          std::lock_guard<std::mutex> lock(mutex);
          if (queue.size() < capacity) {
            queue.push_back(i);
            pushed = true;
          }
        }
        if (pushed)
          ++i;
        else
          std::this_thread::yield();
      }
    });
    std::uint64_t received = 0;
    while (received < kItemsPerIteration) {
      bool popped = false;
      {
        std::lock_guard<std::mutex> lock(mutex);
        if (!queue.empty()) {
          checksum += queue.front();
          queue.pop_front();
          popped = true;
        }
      }
      if (popped)
        ++received;
      else
        std::this_thread::yield();
    }
    producer.join();
  }
  benchmark::DoNotOptimize(checksum);
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * kItemsPerIteration));
}
BENCHMARK(BM_MutexDequeTwoThreadsYield)
    ->Name("ring/mutex_deque_yield")
    ->Arg(1024)
    ->Arg(65536)
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);

// ---- the queue operations alone: push a batch then pop it, one thread (no contention) ----
void BM_SpscRingSameThread(benchmark::State& state) {
  SpscRing<std::uint64_t> ring(1024);
  std::uint64_t checksum = 0;
  for (auto _ : state) {
    for (std::uint64_t i = 0; i < 512; ++i) ring.try_push(i);
    std::uint64_t v = 0;
    while (ring.try_pop(v)) checksum += v;
  }
  benchmark::DoNotOptimize(checksum);
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()) * 512);
}
BENCHMARK(BM_SpscRingSameThread)->Name("ring_one_thread/spsc");

void BM_MutexDequeSameThread(benchmark::State& state) {
  std::mutex mutex;
  std::deque<std::uint64_t> queue;
  std::uint64_t checksum = 0;
  for (auto _ : state) {
    for (std::uint64_t i = 0; i < 512; ++i) {
      std::lock_guard<std::mutex> lock(mutex);
      queue.push_back(i);
    }
    for (;;) {
      std::lock_guard<std::mutex> lock(mutex);
      if (queue.empty()) break;
      checksum += queue.front();
      queue.pop_front();
    }
  }
  benchmark::DoNotOptimize(checksum);
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()) * 512);
}
BENCHMARK(BM_MutexDequeSameThread)->Name("ring_one_thread/mutex_deque");

// ---- latency: ping-pong over two queues; one-way latency = round trip / 2 ----
template <typename Queue>
void ping_pong(benchmark::State& state, Queue& ping, Queue& pong) {
  constexpr int kRounds = 20000;
  std::vector<std::int64_t> samples;
  samples.reserve(kRounds);
  std::atomic<bool> stop{false};
  std::thread echo([&] {
    std::uint64_t v = 0;
    while (!stop.load(std::memory_order_relaxed))
      if (ping.pop(v))
        while (!pong.push(v)) {}
  });
  std::vector<std::int64_t> all;
  for (auto _ : state) {
    samples.clear();
    for (int i = 0; i < kRounds; ++i) {
      const std::int64_t t0 = now_ns();
      while (!ping.push(static_cast<std::uint64_t>(i))) {}
      std::uint64_t v = 0;
      while (!pong.pop(v)) {}
      samples.push_back((now_ns() - t0) / 2);
    }
    all.insert(all.end(), samples.begin(), samples.end());
  }
  stop.store(true);
  echo.join();
  std::sort(all.begin(), all.end());
  state.counters["one_way_p50_ns"] = static_cast<double>(all[all.size() / 2]);
  state.counters["one_way_p99_ns"] = static_cast<double>(all[all.size() * 99 / 100]);
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()) * kRounds);
}

struct SpscAdapter {
  SpscRing<std::uint64_t> ring{1024};
  bool push(std::uint64_t v) { return ring.try_push(v); }
  bool pop(std::uint64_t& v) { return ring.try_pop(v); }
};
struct MutexDequeAdapter {
  std::mutex mutex;
  std::deque<std::uint64_t> queue;
  bool push(std::uint64_t v) {
    std::lock_guard<std::mutex> lock(mutex);
    queue.push_back(v);
    return true;
  }
  bool pop(std::uint64_t& v) {
    std::lock_guard<std::mutex> lock(mutex);
    if (queue.empty()) return false;
    v = queue.front();
    queue.pop_front();
    return true;
  }
};

void BM_SpscLatency(benchmark::State& state) {
  SpscAdapter ping, pong;
  ping_pong(state, ping, pong);
}
BENCHMARK(BM_SpscLatency)->Name("latency/spsc")->UseRealTime()->Unit(benchmark::kMillisecond);

void BM_MutexDequeLatency(benchmark::State& state) {
  MutexDequeAdapter ping, pong;
  ping_pong(state, ping, pong);
}
BENCHMARK(BM_MutexDequeLatency)
    ->Name("latency/mutex_deque")
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);

// ---- scheduler overhead per job (sim clock, empty jobs) ----
class EmptyPlugin final : public kestrel::Plugin {
 public:
  void configure(kestrel::PluginContext&) override {}
  void step(const kestrel::StepContext&) override {}
};

void BM_SchedulerOverheadPerJob(benchmark::State& state) {
  const int tasks = static_cast<int>(state.range(0));
  const int workers = static_cast<int>(state.range(1));
  constexpr kestrel::Nanoseconds kPeriod = 1'000'000;  // 1 kHz each
  constexpr std::int64_t kJobsPerTask = 20000;
  std::int64_t jobs = 0;
  for (auto _ : state) {
    state.PauseTiming();
    std::vector<kestrel::TaskSetup> setups;
    for (int i = 0; i < tasks; ++i) {
      kestrel::TaskSetup t;
      t.spec.name = "t" + std::to_string(i);
      t.spec.plugin = "empty";
      t.plugin = std::make_unique<EmptyPlugin>();
      t.spec.period_ns = kPeriod;
      t.spec.offset_ns = i * 1000;  // distinct instants, like a real schedule
      t.spec.worker = i;
      setups.push_back(std::move(t));
    }
    kestrel::SchedulerOptions o;
    o.clock = kestrel::ClockKind::kSim;
    o.workers = workers;
    o.duration_ns = kJobsPerTask * kPeriod;
    kestrel::Scheduler scheduler(o, std::move(setups), {});
    state.ResumeTiming();
    const auto r = scheduler.run();
    for (const auto& t : r.tasks) jobs += t.jobs;
  }
  state.SetItemsProcessed(jobs);
  state.counters["time_per_job"] = benchmark::Counter(
      static_cast<double>(jobs), benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_SchedulerOverheadPerJob)
    ->Name("scheduler/sim")
    ->Args({4, 1})
    ->Args({4, 2})
    ->ArgNames({"tasks", "workers"})
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
