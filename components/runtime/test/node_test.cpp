// The node's loop: work handed over with post and run_or_post runs one piece at a time (never beside a hook,
// a tick or another piece) and, from any one thread, in the order it was handed over, whether it ran inline
// on the handing thread or queued on the loop's. In process, one participant on domain 101 (nobody else's).
#include "rehab/components/node.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <mutex>
#include <thread>
#include <vector>

namespace rehab::components {
namespace {

// Counts who is inside the component at once; ticks every millisecond while active.
class OneAtATime final : public Component {
 public:
  void enter() {
    if (inside_.fetch_add(1) != 0) overlapped_ = true;
    // Long enough for another thread to try to come in while this one is inside.
    const auto until = Clock::now() + std::chrono::microseconds(2);
    while (Clock::now() < until) {
    }
    inside_.fetch_sub(1);
  }
  Clock::time_point on_tick(Clock::time_point now) override {
    enter();
    ++ticks_;
    return now + std::chrono::milliseconds(1);
  }
  bool overlapped() const { return overlapped_; }
  int ticks() const { return ticks_; }

 private:
  std::atomic<int> inside_{0};
  std::atomic<bool> overlapped_{false};
  std::atomic<int> ticks_{0};
};

TEST(NodeLoop, WorkRunsOneAtATimeAndInTheOrderEachThreadHandedItOver) {
  load_profiles(std::string(REHAB_COMPONENTS_CONFIG_DIR) + "/qos_profiles.xml");
  Node::Options options;
  options.name = "node_loop_test";
  options.domain_id = 101;
  options.participant_profile = "rehab_loopback";
  options.autostart = true;
  options.diagnostics_period_s = 0.01;
  Node node(options);
  OneAtATime component;
  int exit_code = -1;
  std::thread loop([&] { exit_code = node.run(component); });

  constexpr int kThreads = 3;
  constexpr int kPerThread = 4000;
  std::mutex seen_mutex;
  std::vector<std::vector<int>> seen(kThreads);
  std::atomic<int> done{0};
  std::vector<std::thread> producers;
  for (int t = 0; t < kThreads; ++t) {
    producers.emplace_back([&, t] {
      for (int i = 0; i < kPerThread; ++i) {
        auto work = [&, t, i] {
          component.enter();
          {
            std::lock_guard<std::mutex> lock(seen_mutex);
            seen[static_cast<std::size_t>(t)].push_back(i);
          }
          ++done;
        };
        // A command-like post now and then between samples: the next sample must not overtake it.
        if (i % 3 == 0)
          node.post(work);
        else
          node.run_or_post(work);
        if (i % 64 == 0) std::this_thread::sleep_for(std::chrono::microseconds(200));
      }
    });
  }
  for (std::thread& p : producers) p.join();
  const auto deadline = Clock::now() + std::chrono::seconds(30);
  while (done.load() < kThreads * kPerThread && Clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  node.request(Transition::kShutdown, "test over");
  loop.join();

  EXPECT_EQ(exit_code, 0);
  EXPECT_EQ(done.load(), kThreads * kPerThread);
  EXPECT_FALSE(component.overlapped()) << "two threads were inside the component at once";
  EXPECT_GT(component.ticks(), 0);
  for (int t = 0; t < kThreads; ++t) {
    const std::vector<int>& order = seen[static_cast<std::size_t>(t)];
    ASSERT_EQ(order.size(), static_cast<std::size_t>(kPerThread)) << "thread " << t;
    for (int i = 0; i < kPerThread; ++i)
      ASSERT_EQ(order[static_cast<std::size_t>(i)], i) << "thread " << t << ": work out of order";
  }
}

}  // namespace
}  // namespace rehab::components
