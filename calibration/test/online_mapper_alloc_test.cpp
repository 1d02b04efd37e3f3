// OnlineMapper::push allocates nothing on the samples that close no cycle (its header's promise, the rig's
// real-time path): every operator new of this test program is counted, and the counter is read around each
// push of real walks, from the first sample on, in every mode, of a plain model and of a population/self
// blend (two models restored per cycle). Its own executable: the counting replaces the
// global operator new.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "counting_new.hpp"
#include "rehab/calibration/calibrate.hpp"
#include "rehab/core/online_mapper.hpp"
#include "rehab/io/load.hpp"

namespace rehab {
namespace {

std::string bandai(const std::string& style, int i) {
  return std::string(REHAB_DATA_DIR) + "/bandai-namco-2/dataset-2_walk_" + style + "_00" + std::to_string(i) +
         ".bvh";
}

TEST(OnlineMapperAllocations, NoneOnPushesThatCloseNoCycle) {
  std::vector<Trial> trials;
  for (int i = 1; i <= 7; ++i) trials.push_back(io::load_trial(bandai("normal", i), io::LoadOptions{}));
  const auto plain = std::make_shared<const Model>(calibration::calibrate(trials, MethodParams{}).model);
  // A population/self blend plays two models' curves mixed: the mixing happens at the cycle's close only.
  std::vector<Trial> others;
  for (int i = 1; i <= 4; ++i) others.push_back(io::load_trial(bandai("elderly", i), io::LoadOptions{}));
  auto blended = std::make_shared<Model>(calibration::calibrate(others, MethodParams{}).model);
  blended->blend.emplace();
  blended->blend->self_weight = 0.4;
  blended->blend->prior = plain;
  // Unseen walks of other styles: cycles of other lengths, rejected cycles, out-of-calibration ones.
  std::vector<Trial> walks{io::load_trial(bandai("normal", 8), io::LoadOptions{}),
                           io::load_trial(bandai("elderly", 1), io::LoadOptions{}),
                           io::load_trial(bandai("youthful", 2), io::LoadOptions{})};
  // And with the arm's scale and offset learned from the session's first cycles.
  Model adapting = *plain;
  adapting.params.amplitude.adapt_cycles = 3;
  adapting.params.amplitude.adapt_offset = 1;
  const auto adapted = std::make_shared<const Model>(adapting);
  for (const std::shared_ptr<const Model>& model : {plain, adapted, std::shared_ptr<const Model>(blended)})
    for (MapperMode mode : all_mapper_modes()) {
      OnlineMapper mapper(model, mode);
      long plain_pushes = 0, allocating_plain_pushes = 0, cycles = 0;
      for (int lap = 0; lap < 2; ++lap) {  // the second lap: after a reset, as a session restart does
        double t0 = 0.0;
        for (const Trial& walk : walks) {
          for (std::size_t i = 0; i < walk.size(); ++i) {
            const ArmSample s{t0 + walk.time_s[i], walk.angle(Channel::kShoulder)[i],
                              walk.angle(Channel::kElbow)[i]};
            const long before = bench::g_allocations.load();
            const MapperStep step = mapper.push(s);
            const long allocated = bench::g_allocations.load() - before;
            if (step.closed) {
              ++cycles;
              continue;
            }
            ++plain_pushes;
            if (allocated > 0) ++allocating_plain_pushes;
          }
          t0 += walk.duration_s() + 1.0;  // a pause between walks: the segmenter sees a gap in time
        }
        mapper.reset();
      }
      SCOPED_TRACE(model->blend ? "blended model" : model == adapted ? "adapting model" : "plain model");
      EXPECT_GT(cycles, 20) << to_string(mode);
      EXPECT_GT(plain_pushes, 1000) << to_string(mode);
      EXPECT_EQ(allocating_plain_pushes, 0) << to_string(mode) << ": " << allocating_plain_pushes << " of "
                                            << plain_pushes << " pushes that closed no cycle allocated";
    }
}

}  // namespace
}  // namespace rehab
