// Latency counters for the benchmarks: median, p99 and max of per-call times [µs].
#pragma once

#include <benchmark/benchmark.h>

#include <algorithm>
#include <vector>

namespace flexlab::bench {

/// Sets median_us, p99_us and max_us from the samples (sorted in place; none: no counters).
inline void report_latency(benchmark::State& state, std::vector<double>& us) {
  if (us.empty()) return;
  std::sort(us.begin(), us.end());
  const auto at = [&](double p) {
    return us[std::min(us.size() - 1, static_cast<std::size_t>(p * static_cast<double>(us.size())))];
  };
  state.counters["median_us"] = at(0.5);
  state.counters["p99_us"] = at(0.99);
  state.counters["max_us"] = us.back();
}

}  // namespace flexlab::bench
