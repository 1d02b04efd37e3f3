#include "file_source.hpp"

#include <cmath>
#include <iostream>

#include "rehab/core/error.hpp"

namespace rehab::components {

FileSourceParams read_file_source_params(Params& p) {
  FileSourceParams o;
  o.file = p.get_string("replay.file", "");
  o.speed = p.get_double("replay.speed", 1.0, 1e-3, 1000.0);
  o.loop = p.get_bool("replay.loop", false);
  o.exit_when_done = p.get_bool("replay.exit_when_done", false);
  o.wait_timeout_s = p.get_double("replay.wait_timeout_s", 10.0, 0.0, 3600.0);
  return o;
}

FileSource::FileSource(Node& node, FileSourceParams params, io::LoadOptions load, bool publish_leg,
                       bool publish_healthy)
    : node_(node),
      params_(std::move(params)),
      load_(std::move(load)),
      publish_leg_(publish_leg),
      publish_healthy_(publish_healthy) {}

void FileSource::configure(SourceSink& sink) {
  const std::string& file = params_.file;
  Trial trial = io::load_trial(file, load_);  // validated whole, or an InputError naming the field
  require(trial.size() >= 2, file + ": fewer than 2 samples");
  Trial healthy;
  if (publish_healthy_) {
    io::LoadOptions other = load_;
    other.side = opposite(load_.side);
    healthy = io::load_trial(file, other);
    require(healthy.size() == trial.size(), file + ": the healthy pair (replay.publish_healthy) has " +
                                                std::to_string(healthy.size()) +
                                                " samples, the driving pair " + std::to_string(trial.size()));
  }
  trial_ = std::move(trial);
  healthy_ = std::move(healthy);
  sink_ = &sink;
  next_ = 0;
  loops_ = 0;
  std::cerr << "rehab-sensor-bridge: " << file << ": " << trial_.size() << " samples at " << trial_.rate_hz
            << " Hz (" << trial_.duration_s() << " s), x" << params_.speed << (params_.loop ? ", loop" : "")
            << "\n";
}

void FileSource::activate(Clock::time_point now) {
  started_ = false;
  activated_at_ = now;
}

Clock::time_point FileSource::tick(Clock::time_point now) {
  if (!started_) {
    // Wait for the expected subscribers so that nothing is replayed into the void; with the leg stream,
    // on both streams: a calibration session or a recorder must not miss the first leg samples.
    const bool matched = sink_->subscribers_matched();
    const bool timed_out = params_.wait_timeout_s > 0.0 &&
                           now - activated_at_ > std::chrono::duration<double>(params_.wait_timeout_s);
    if (!matched && !timed_out) return now + std::chrono::milliseconds(10);
    if (!matched) waited_out_ = true;
    started_ = true;
    anchor_wall_ = now;
    anchor_t_ = sample_time(next_);
  }
  while (next_ < trial_.size() || params_.loop) {
    if (next_ >= trial_.size()) {
      next_ = 0;
      ++loops_;
    }
    const double t = sample_time(next_);
    const auto due = anchor_wall_ + std::chrono::duration_cast<Clock::duration>(
                                        std::chrono::duration<double>((t - anchor_t_) / params_.speed));
    if (due > now) return due;
    sink_->offer(trial_sample(next_, t));
    ++next_;
  }
  // The replay's end is the stream's normal end: downstream holds instead of stopping on the silence.
  sink_->end_stream();
  // Shutdown takes the cleanup path, which waits for every subscriber to acknowledge the last samples.
  if (!done_ && params_.exit_when_done) node_.request(Transition::kShutdown, "replay finished");
  done_ = true;
  return Clock::time_point::max();
}

void FileSource::diagnose(Diagnosis& d) const {
  d.add("file", params_.file);
  d.add("samples_in_trial", static_cast<std::uint64_t>(trial_.size()));
  d.add("loops_completed", static_cast<std::uint64_t>(loops_));
}

void FileSource::diagnose_last(Diagnosis& d) const {
  if (waited_out_) d.raise(1, "started before replay.min_subscribers subscribers were matched");
  if (done_) d.raise(0, "replay finished");
}

// Trial time, shifted by one trial length plus one period per completed loop so that stamps keep rising.
double FileSource::sample_time(std::size_t i) const {
  const double period = trial_.duration_s() + 1.0 / trial_.rate_hz;
  return trial_.time_s[i] + static_cast<double>(loops_) * period;
}

SourceSample FileSource::trial_sample(std::size_t i, double t) const {
  SourceSample s;
  s.seq = static_cast<std::uint64_t>(loops_) * trial_.size() + i;
  // As to_stamp rounds: the stamp of a file sample is the one it always had.
  s.time_ns = std::isfinite(t) && std::abs(t) < 9e9 ? std::llround(t * 1e9) : -1;
  for (std::size_t c = 0; c < kChannelCount; ++c) s.angles_deg[c] = trial_.angles_deg[c][i];
  s.has_leg = publish_leg_;
  if (publish_healthy_) {
    for (std::size_t c = 0; c < kChannelCount; ++c) s.healthy_deg[c] = healthy_.angles_deg[c][i];
    s.has_healthy = true;
  }
  return s;
}

}  // namespace rehab::components
