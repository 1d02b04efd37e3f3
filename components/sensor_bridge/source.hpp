// The sensor bridge's sources behind one seam: each source (file, udp, imu, mvn) is its own file and hands
// its samples to the bridge (main.cpp), which validates (SampleValidator), stamps and publishes them the
// same way for all, and ends the streams (end_of_stream).
//
//   class MySource final : public SampleSource {            // the bridge drives it by its lifecycle:
//     void configure(SourceSink& sink) override;            //   open the file / socket / readers
//     Clock::time_point tick(Clock::time_point now) override; //   (file) replay what is due
//     void diagnose(Diagnosis& d) const override;           //   its own counters
//   };
//   sink.offer(sample);   // on the node's thread: validated, stamped, published
//
// Every call on a source and on the sink happens on the node's thread; a source with a thread of its own
// (udp, mvn) or DDS listeners (imu) posts its work there (Node::post).
#pragma once

#include <cstdint>
#include <string>

#include "rehab/components/node.hpp"
#include "rehab/components/udp_datagram.hpp"
#include "sample_validator.hpp"

namespace rehab::components {

class SourceSink {
 public:
  virtual ~SourceSink() = default;
  // A sample: validated, stamped and published on every stream the bridge publishes.
  virtual void offer(const SourceSample& s) = 0;
  // The stream's normal end: one end_of_stream message on every stream, once per stream.
  virtual void end_stream() = 0;
  // A malformed sample datagram (udp source): counted by reason by the bridge's validator.
  virtual void count_malformed(udp::DecodeError error) = 0;
  // Logs `what` once per kind (its text before the first comma); further ones are only counted.
  virtual void log_once(const std::string& what) = 0;
  // Stamps count from this source time (ns), not from the first sample offered (the imu source publishes
  // from its N-pose's end, stamped from its first sample).
  virtual void set_origin(std::int64_t ns) = 0;
  // Every expected subscriber is matched (replay.min_subscribers, ...): when the file replay may start.
  virtual bool subscribers_matched() const = 0;
};

class SampleSource {
 public:
  virtual ~SampleSource() = default;
  // Opens what the source reads: an InputError names the parameter or file (the node exits 2).
  virtual void configure(SourceSink& sink) = 0;
  virtual void activate(Clock::time_point now) { (void)now; }
  // When the node should tick it next; sources that publish as samples arrive never need it.
  virtual Clock::time_point tick(Clock::time_point now) {
    (void)now;
    return Clock::time_point::max();
  }
  virtual void deactivate() {}
  // Closes what configure opened; nothing of it is used afterwards.
  virtual void cleanup() {}
  virtual void diagnose(Diagnosis& d) const = 0;
  // Raised after the bridge's own (the file source's end of replay is the last word).
  virtual void diagnose_last(Diagnosis& d) const { (void)d; }
};

}  // namespace rehab::components
