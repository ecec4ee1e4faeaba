#pragma once
// Publishing jitter of the plant loop: the deviation of each publish instant from its ideal,
// absolute schedule (start + k * period), in nanoseconds.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include <time.h>

#include <nlohmann/json.hpp>

namespace modeshaper::plant {

class Jitter {
 public:
  explicit Jitter(long period_ns) : period_ns_(period_ns) {}

  void Record(const timespec& t) {
    const std::int64_t ns = static_cast<std::int64_t>(t.tv_sec) * 1000000000LL + t.tv_nsec;
    if (count_ == 0) first_ = ns;
    const std::int64_t ideal = first_ + static_cast<std::int64_t>(count_) * period_ns_;
    if (count_ > 0) deviations_.push_back(ns - ideal);
    if (count_ > 0) intervals_.push_back(ns - last_);
    last_ = ns;
    ++count_;
  }

  nlohmann::json ReportJson() const {
    auto pct = [](std::vector<std::int64_t> v, double q) -> double {
      if (v.empty()) return 0;
      std::sort(v.begin(), v.end());
      return static_cast<double>(v[static_cast<std::size_t>(q * (v.size() - 1))]);
    };
    std::vector<std::int64_t> abs_dev(deviations_.size());
    std::transform(deviations_.begin(), deviations_.end(), abs_dev.begin(), [](std::int64_t d) { return d < 0 ? -d : d; });
    return {{"period_ns", period_ns_},
            {"samples", count_},
            {"lateness_ns", {{"p50", pct(abs_dev, 0.5)}, {"p99", pct(abs_dev, 0.99)}, {"p999", pct(abs_dev, 0.999)},
                             {"max", pct(abs_dev, 1.0)}}},
            {"interval_ns", {{"p1", pct(intervals_, 0.01)}, {"p50", pct(intervals_, 0.5)}, {"p99", pct(intervals_, 0.99)},
                             {"max", pct(intervals_, 1.0)}}}};
  }

 private:
  long period_ns_;
  std::uint64_t count_ = 0;
  std::int64_t first_ = 0, last_ = 0;
  std::vector<std::int64_t> deviations_, intervals_;
};

}  // namespace modeshaper::plant
