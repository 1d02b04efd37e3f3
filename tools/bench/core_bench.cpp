// rehab-bench-core: what the method costs (docs/BENCHMARKS.md "Core"), with Google Benchmark.
//   BM_MapperPush/<mode>/<model cycles>  OnlineMapper::push over a real walk stream: the plain push (no cycle
//                                        closes) in ns, the cycle end's p50/p99/max in us, and the heap
//                                        allocations per plain push (this program counts every operator
//                                        new); with the model of the bundled walks and of a 10,000-cycle
//                                        population (population.hpp)
//   BM_Calibrate/<cycles>                calibration::calibrate of a perturbed population of that many
//                                        cycles, one run per repetition
//   BM_MapperStateBytes                  the bytes of state one patient stream holds (mapper + its buffers)
//
//   rehab-bench-core --benchmark_out=out/bench/core.json --benchmark_out_format=json [--quick]
// --quick: calibration up to 10^3 cycles, the large model left out (the CI smoke run).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <map>
#include <new>

#include "counting_new.hpp"
#include "latency_stats.hpp"
#include "population.hpp"
#include "rehab/calibration/calibrate.hpp"
#include "rehab/core/online_mapper.hpp"
#include "rehab/io/load.hpp"

namespace rehab::bench {
namespace {

using Clock = std::chrono::steady_clock;

std::vector<Trial> bandai_trials() {
  static const std::vector<Trial> trials = [] {
    std::vector<Trial> out;
    const std::string dir = std::string(REHAB_DATA_DIR) + "/bandai-namco-2/";
    for (const char* style :
         {"active", "elderly", "exhausted", "feminine", "masculine", "normal", "youthful"})
      for (int i = 1; i <= 4; ++i)
        out.push_back(io::load_trial(dir + "dataset-2_walk_" + style + "_00" + std::to_string(i) + ".bvh",
                                     io::LoadOptions{}));
    return out;
  }();
  return trials;
}

// Calibration trials for a model of about `cycles` cycles (the bundled walks hold about 5.5 each).
std::vector<Trial> population_of(std::size_t cycles) {
  const std::size_t trials = std::max<std::size_t>(4, cycles * 2 / 11);
  return perturbed_population(bandai_trials(), trials, 1);
}

std::shared_ptr<const Model> model_of(std::size_t cycles) {
  static std::map<std::size_t, std::shared_ptr<const Model>> cache;
  auto& m = cache[cycles];
  if (!m)
    m = std::make_shared<const Model>(
        calibration::calibrate(cycles == 0 ? bandai_trials() : population_of(cycles), MethodParams{}).model);
  return m;
}

// The arm of every bundled walk, one after the other with a second's pause, as one stream.
const std::vector<ArmSample>& arm_stream() {
  static const std::vector<ArmSample> stream = [] {
    std::vector<ArmSample> out;
    double t0 = 0.0;
    for (const Trial& t : bandai_trials()) {
      for (std::size_t i = 0; i < t.size(); ++i)
        out.push_back({t0 + t.time_s[i], t.angle(Channel::kShoulder)[i], t.angle(Channel::kElbow)[i]});
      t0 += t.duration_s() + 1.0;
    }
    return out;
  }();
  return stream;
}

double clock_overhead_ns() {
  static const double ns = [] {
    const int n = 200000;
    const auto a = Clock::now();
    for (int i = 0; i < n; ++i) benchmark::DoNotOptimize(Clock::now());
    return std::chrono::duration<double, std::nano>(Clock::now() - a).count() / n;
  }();
  return ns;
}

void BM_MapperPush(benchmark::State& state) {
  const MapperMode mode = all_mapper_modes()[static_cast<std::size_t>(state.range(0))];
  const auto model = model_of(static_cast<std::size_t>(state.range(1)));
  const std::vector<ArmSample>& stream = arm_stream();
  const double lap_s = stream.back().t + 1.0;
  OnlineMapper mapper(model, mode);
  std::size_t i = 0;
  double t_offset = 0.0;
  double plain_ns = 0.0;
  long plain = 0, plain_allocations = 0;
  std::vector<double> cycle_end_us;
  for (auto _ : state) {
    ArmSample s = stream[i];
    s.t += t_offset;
    if (++i == stream.size()) i = 0, t_offset += lap_s;
    const long allocations_before = g_allocations.load(std::memory_order_relaxed);
    const auto a = Clock::now();
    MapperStep step = mapper.push(s);
    const auto b = Clock::now();
    benchmark::DoNotOptimize(step);
    const double ns = std::chrono::duration<double, std::nano>(b - a).count();
    if (step.closed) {
      cycle_end_us.push_back(ns / 1000.0);
    } else {
      plain_ns += ns;
      ++plain;
      plain_allocations += g_allocations.load(std::memory_order_relaxed) - allocations_before;
    }
  }
  state.SetLabel(std::string(to_string(mode)) + ", model of " +
                 std::to_string(model->calibration_features.rows()) + " cycles");
  if (plain > 0) {
    state.counters["plain_push_ns"] = plain_ns / static_cast<double>(plain) - clock_overhead_ns();
    state.counters["allocs_per_plain_push"] =
        static_cast<double>(plain_allocations) / static_cast<double>(plain);
  }
  if (!cycle_end_us.empty()) {
    const LatencySummary c = summarize_latencies(cycle_end_us, cycle_end_us.size());
    state.counters["cycle_end_p50_us"] = c.p50_us;
    state.counters["cycle_end_p99_us"] = c.p99_us;
    state.counters["cycle_end_max_us"] = c.max_us;
    state.counters["cycle_ends"] = static_cast<double>(c.received);
  }
}

void BM_Calibrate(benchmark::State& state) {
  const std::vector<Trial> trials = population_of(static_cast<std::size_t>(state.range(0)));
  std::size_t cycles = 0;
  for (auto _ : state) {
    const calibration::Result r = calibration::calibrate(trials, MethodParams{});
    cycles = static_cast<std::size_t>(r.model.calibration_features.rows());
    benchmark::DoNotOptimize(r);
  }
  state.counters["cycles"] = static_cast<double>(cycles);
  state.counters["trials"] = static_cast<double>(trials.size());
  state.SetLabel(std::to_string(cycles) + " cycles");
}

void BM_MapperStateBytes(benchmark::State& state) {
  const auto model = model_of(0);
  long bytes = 0;
  for (auto _ : state) {
    const long before = g_allocated_bytes.load();
    auto mapper = std::make_unique<OnlineMapper>(model, MapperMode::kWholeCycle);
    bytes = g_allocated_bytes.load() - before;  // the mapper and every buffer it sizes up front
    benchmark::DoNotOptimize(mapper);
  }
  state.counters["bytes_per_stream"] = static_cast<double>(bytes);
}

void register_all(bool quick) {
  const long modes = static_cast<long>(all_mapper_modes().size());
  for (long m = 0; m < modes; ++m) {
    benchmark::RegisterBenchmark("BM_MapperPush", BM_MapperPush)->Args({m, 0})->Iterations(200000);
    if (!quick)
      benchmark::RegisterBenchmark("BM_MapperPush", BM_MapperPush)->Args({m, 10000})->Iterations(200000);
  }
  for (long cycles : {100L, 1000L, 10000L, 100000L}) {
    if (quick && cycles > 1000) break;
    // 10^5 cycles take minutes per run on this machine kind: one repetition (its min = median = max).
    benchmark::RegisterBenchmark("BM_Calibrate", BM_Calibrate)
        ->Arg(cycles)
        ->Iterations(1)
        ->Repetitions(cycles >= 100000 ? 1 : 3)
        ->Unit(benchmark::kMillisecond);
  }
  benchmark::RegisterBenchmark("BM_MapperStateBytes", BM_MapperStateBytes)->Iterations(10);
}

}  // namespace
}  // namespace rehab::bench

int main(int argc, char** argv) {
  bool quick = false;
  std::vector<char*> args;
  for (int i = 0; i < argc; ++i) {
    if (std::strcmp(argv[i], "--quick") == 0)
      quick = true;
    else
      args.push_back(argv[i]);
  }
  int n = static_cast<int>(args.size());
  benchmark::Initialize(&n, args.data());
  if (benchmark::ReportUnrecognizedArguments(n, args.data())) return 2;
  try {
    rehab::bench::register_all(quick);
    benchmark::RunSpecifiedBenchmarks();
  } catch (const std::exception& e) {
    std::cerr << "rehab-bench-core: " << e.what() << "\n";
    return 1;
  }
  benchmark::Shutdown();
  return 0;
}
