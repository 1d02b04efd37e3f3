// The sensor bridge's file source (source.kind file): replays a recorded trial (any importer format: .c3d
// .bvh .amc .csv) in real time or at replay.speed times real time, optionally looped, with the healthy pair
// from the same file (replay.publish_healthy).
//
//   rehab::components::FileSource file(node, read_file_source_params(params), load_options, leg, healthy);
//   file.configure(sink);   // loads and validates the trial: InputError naming the file and field
//   next = file.tick(now);  // offers every sample due, then says when the next one is
#pragma once

#include <cstddef>
#include <string>

#include "rehab/components/params.hpp"
#include "rehab/core/trial.hpp"
#include "rehab/io/load.hpp"
#include "source.hpp"

namespace rehab::components {

struct FileSourceParams {
  std::string file;  // replay.file
  double speed = 1.0;
  bool loop = false;
  bool exit_when_done = false;
  double wait_timeout_s = 10.0;
};
FileSourceParams read_file_source_params(Params& p);

class FileSource final : public SampleSource {
 public:
  FileSource(Node& node, FileSourceParams params, io::LoadOptions load, bool publish_leg,
             bool publish_healthy);
  void configure(SourceSink& sink) override;
  void activate(Clock::time_point now) override;
  Clock::time_point tick(Clock::time_point now) override;
  void deactivate() override { started_ = false; }  // resumes with the next sample, re-anchored
  void diagnose(Diagnosis& d) const override;
  void diagnose_last(Diagnosis& d) const override;

 private:
  double sample_time(std::size_t i) const;
  SourceSample trial_sample(std::size_t i, double t) const;

  Node& node_;
  FileSourceParams params_;
  io::LoadOptions load_;
  bool publish_leg_, publish_healthy_;
  SourceSink* sink_ = nullptr;
  Trial trial_, healthy_;
  std::size_t next_ = 0, loops_ = 0;
  bool started_ = false, waited_out_ = false, done_ = false;
  Clock::time_point activated_at_, anchor_wall_;
  double anchor_t_ = 0.0;
};

}  // namespace rehab::components
