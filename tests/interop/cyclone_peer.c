// rehab-cyclone-peer: an Eclipse Cyclone DDS participant (a second DDS vendor) for the wire-format interop
// test (tests/dds/cyclone_interop_test.cpp). Its types are compiled by Cyclone's idlc from the same IDL files
// as ours (tests/interop/cmake/cyclone_idlc.cmake), under the ROS 2 DDS type names.
//
// It drives one Fast DDS component's lifecycle from Cyclone and reads the JointState stream it publishes:
//   1. waits for --command-readers matched readers of rt/rehab/lifecycle/command, sends CONFIGURE to --node;
//   2. waits for a matched writer of --topic (created by the configured component), sends ACTIVATE;
//   3. prints every sample of --topic until --count of them, then sends SHUTDOWN and waits for its acks.
// With --echo-topic, it also writes every sample it read, unchanged, on that topic (after waiting for one
// matched reader of it before step 2): the other direction for the same type.
// Everything is bounded by --timeout seconds in all.
//
//   CYCLONEDDS_URI=file://$PWD/components/config/cyclonedds_loopback.xml build/tests/rehab-cyclone-peer
//       --domain 150 --node sensor_bridge --topic rt/rehab/arm/joint_states --count 1000 --timeout 60
//       [--command-readers 1] [--echo-topic rt/rehab_test/cyclone_echo]
//
// Output, one line per event on stdout (doubles as %.17g and as their IEEE-754 bits, NaN included):
//   command sec=<s> nanosec=<ns> frame_id=<text> node=<text> transition=<id>
//   sample sec=<s> nanosec=<ns> frame_id=<text> name=<a>,<b> position=<x>,<y> position_bits=<hex>,<hex>
//          velocity=... velocity_bits=... effort=... effort_bits=...
// Exit status: 0 done, 1 DDS error or timeout (the reason on stderr), 2 bad command line.
#include <inttypes.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "dds/dds.h"
#include "rehab_msgs/msg/LifecycleCommand.h"
#include "sensor_msgs/msg/JointState.h"

static const char* const kCommandTopic = "rt/rehab/lifecycle/command";

typedef struct Options {
  int domain;
  const char* node;
  const char* topic;
  long count;
  double timeout_s;
  int command_readers;
  const char* echo_topic;  // NULL: no echo
} Options;

static void usage(const char* why) {
  fprintf(stderr,
          "rehab-cyclone-peer: %s\n"
          "usage: rehab-cyclone-peer --domain ID --node NAME --topic TOPIC --count N [--timeout S]"
          " [--command-readers K] [--echo-topic TOPIC]\n",
          why);
  exit(2);
}

static long parse_long(const char* flag, const char* text, long min, long max) {
  char* end = NULL;
  const long v = strtol(text, &end, 10);
  if (end == text || *end != '\0' || v < min || v > max) {
    fprintf(stderr, "rehab-cyclone-peer: %s: '%s' is not an integer in [%ld, %ld]\n", flag, text, min, max);
    exit(2);
  }
  return v;
}

static Options parse_options(int argc, char** argv) {
  Options o = {-1, NULL, NULL, -1, 60.0, 1, NULL};
  for (int i = 1; i < argc; i += 2) {
    if (i + 1 >= argc) usage("every option takes a value");
    const char* flag = argv[i];
    const char* value = argv[i + 1];
    if (strcmp(flag, "--domain") == 0) {
      o.domain = (int)parse_long(flag, value, 0, 232);
    } else if (strcmp(flag, "--node") == 0) {
      o.node = value;
    } else if (strcmp(flag, "--topic") == 0) {
      o.topic = value;
    } else if (strcmp(flag, "--count") == 0) {
      o.count = parse_long(flag, value, 1, 100000000);
    } else if (strcmp(flag, "--timeout") == 0) {
      o.timeout_s = (double)parse_long(flag, value, 1, 3600);
    } else if (strcmp(flag, "--echo-topic") == 0) {
      o.echo_topic = value;
    } else if (strcmp(flag, "--command-readers") == 0) {
      o.command_readers = (int)parse_long(flag, value, 1, 1000);
    } else {
      fprintf(stderr, "rehab-cyclone-peer: unknown option '%s'\n", flag);
      usage("see the usage line");
    }
  }
  if (o.domain < 0 || !o.node || !o.topic || o.count < 0)
    usage("--domain, --node, --topic and --count are required");
  return o;
}

static void fail(const char* what, dds_return_t rc) {
  fprintf(stderr, "rehab-cyclone-peer: %s failed: %s\n", what, dds_strretcode(rc));
  exit(1);
}

// An entity handle, or exit naming what could not be created.
static dds_entity_t checked(dds_entity_t e, const char* what) {
  if (e < 0) fail(what, e);
  return e;
}

// Text fields go on whitespace- and comma-separated lines: anything else would make the line ambiguous.
static const char* printable(const char* s, const char* field) {
  for (const char* p = s; *p; ++p)
    if (*p == ' ' || *p == ',' || *p == '\n' || *p == '\r' || *p == '\t') {
      fprintf(stderr, "rehab-cyclone-peer: %s '%s' contains a space or comma; cannot print it\n", field, s);
      exit(1);
    }
  return s;
}

static void print_doubles(const char* field, const dds_sequence_double* seq) {
  printf(" %s=", field);
  for (uint32_t i = 0; i < seq->_length; ++i) printf("%s%.17g", i ? "," : "", seq->_buffer[i]);
  printf(" %s_bits=", field);
  for (uint32_t i = 0; i < seq->_length; ++i) {
    uint64_t bits;
    memcpy(&bits, &seq->_buffer[i], sizeof bits);
    printf("%s%016" PRIx64, i ? "," : "", bits);
  }
}

static void print_sample(const sensor_msgs_msg_dds__JointState_* m) {
  printf("sample sec=%" PRId32 " nanosec=%" PRIu32 " frame_id=%s name=", m->header.stamp.sec,
         m->header.stamp.nanosec, printable(m->header.frame_id, "frame_id"));
  for (uint32_t i = 0; i < m->name._length; ++i)
    printf("%s%s", i ? "," : "", printable(m->name._buffer[i], "name"));
  print_doubles("position", &m->position);
  print_doubles("velocity", &m->velocity);
  print_doubles("effort", &m->effort);
  printf("\n");
}

static void send_command(dds_entity_t writer, const char* node, uint8_t transition) {
  const dds_time_t now = dds_time();
  rehab_msgs_msg_dds__LifecycleCommand_ c;
  c.header.stamp.sec = (int32_t)(now / DDS_NSECS_IN_SEC);
  c.header.stamp.nanosec = (uint32_t)(now % DDS_NSECS_IN_SEC);
  c.header.frame_id = (char*)"cyclone";
  c.node = (char*)node;
  c.transition = transition;
  const dds_return_t rc = dds_write(writer, &c);
  if (rc != DDS_RETCODE_OK) fail("dds_write of a lifecycle command", rc);
  printf("command sec=%" PRId32 " nanosec=%" PRIu32 " frame_id=%s node=%s transition=%u\n",
         c.header.stamp.sec, c.header.stamp.nanosec, c.header.frame_id, printable(node, "node"),
         (unsigned)transition);
}

// Waits until writer or reader `e` has at least `want` matched remote entities, or exits at `deadline`.
static void wait_matched(dds_entity_t e, bool is_writer, int want, dds_time_t deadline, const char* what) {
  for (;;) {
    uint32_t current = 0;
    if (is_writer) {
      dds_publication_matched_status_t st;
      const dds_return_t rc = dds_get_publication_matched_status(e, &st);
      if (rc != DDS_RETCODE_OK) fail("dds_get_publication_matched_status", rc);
      current = st.current_count;
    } else {
      dds_subscription_matched_status_t st;
      const dds_return_t rc = dds_get_subscription_matched_status(e, &st);
      if (rc != DDS_RETCODE_OK) fail("dds_get_subscription_matched_status", rc);
      current = st.current_count;
    }
    if (current >= (uint32_t)want) return;
    if (dds_time() > deadline) {
      fprintf(stderr, "rehab-cyclone-peer: timed out waiting for %s (%u of %d matched)\n", what, current,
              want);
      exit(1);
    }
    dds_sleepfor(DDS_MSECS(10));
  }
}

int main(int argc, char** argv) {
  setvbuf(stdout, NULL, _IOLBF, 0);  // whole lines: stdout and stderr may share one log file
  const Options o = parse_options(argc, argv);
  const dds_time_t deadline = dds_time() + (dds_duration_t)(o.timeout_s * 1e9);

  // QoS as the rehab profiles (components/config/qos_profiles.xml): streams and commands reliable, volatile.
  // The stream reader keeps all: every sample is printed, none replaced.
  dds_qos_t* reader_qos = dds_create_qos();
  dds_qset_reliability(reader_qos, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
  dds_qset_durability(reader_qos, DDS_DURABILITY_VOLATILE);
  dds_qset_history(reader_qos, DDS_HISTORY_KEEP_ALL, 0);
  // The echo writer keeps all too: with the reader's acknowledgements, nothing echoed is dropped.
  dds_qos_t* echo_qos = dds_create_qos();
  dds_qset_reliability(echo_qos, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
  dds_qset_durability(echo_qos, DDS_DURABILITY_VOLATILE);
  dds_qset_history(echo_qos, DDS_HISTORY_KEEP_ALL, 0);
  dds_qos_t* writer_qos = dds_create_qos();
  dds_qset_reliability(writer_qos, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
  dds_qset_durability(writer_qos, DDS_DURABILITY_VOLATILE);
  dds_qset_history(writer_qos, DDS_HISTORY_KEEP_LAST, 20);

  const dds_entity_t participant =
      checked(dds_create_participant(o.domain, NULL, NULL), "dds_create_participant");
  const dds_entity_t stream_topic =
      checked(dds_create_topic(participant, &sensor_msgs_msg_dds__JointState__desc, o.topic, NULL, NULL),
              "dds_create_topic (JointState)");
  const dds_entity_t command_topic = checked(
      dds_create_topic(participant, &rehab_msgs_msg_dds__LifecycleCommand__desc, kCommandTopic, NULL, NULL),
      "dds_create_topic (LifecycleCommand)");
  const dds_entity_t reader =
      checked(dds_create_reader(participant, stream_topic, reader_qos, NULL), "dds_create_reader");
  const dds_entity_t writer =
      checked(dds_create_writer(participant, command_topic, writer_qos, NULL), "dds_create_writer");
  dds_entity_t echo = 0;
  if (o.echo_topic) {
    const dds_entity_t echo_topic = checked(
        dds_create_topic(participant, &sensor_msgs_msg_dds__JointState__desc, o.echo_topic, NULL, NULL),
        "dds_create_topic (JointState echo)");
    echo = checked(dds_create_writer(participant, echo_topic, echo_qos, NULL), "dds_create_writer (echo)");
  }
  dds_delete_qos(echo_qos);
  dds_delete_qos(reader_qos);
  dds_delete_qos(writer_qos);
  const dds_entity_t waitset = checked(dds_create_waitset(participant), "dds_create_waitset");
  const dds_entity_t readable =
      checked(dds_create_readcondition(reader, DDS_ANY_STATE), "dds_create_readcondition");
  const dds_return_t attached = dds_waitset_attach(waitset, readable, 0);
  if (attached != DDS_RETCODE_OK) fail("dds_waitset_attach", attached);

  wait_matched(writer, true, o.command_readers, deadline, "the lifecycle command readers");
  if (echo) wait_matched(echo, true, 1, deadline, "a reader of the echo topic");
  send_command(writer, o.node, rehab_msgs_msg_dds__LifecycleCommand_Constants_CONFIGURE);
  wait_matched(reader, false, 1, deadline, "a writer of the stream (the configured component)");
  send_command(writer, o.node, rehab_msgs_msg_dds__LifecycleCommand_Constants_ACTIVATE);

  long received = 0;
  while (received < o.count) {
    const dds_time_t now = dds_time();
    if (now > deadline) {
      fprintf(stderr, "rehab-cyclone-peer: timed out after %ld of %ld samples\n", received, o.count);
      return 1;
    }
    const dds_return_t woken = dds_waitset_wait(waitset, NULL, 0, deadline - now);
    if (woken < 0) fail("dds_waitset_wait", woken);
    void* samples[32] = {NULL};  // NULL: Cyclone lends its own buffers
    dds_sample_info_t infos[32];
    const dds_return_t n = dds_take(reader, samples, infos, 32, 32);
    if (n < 0) fail("dds_take", n);
    for (dds_return_t i = 0; i < n; ++i) {
      if (!infos[i].valid_data) continue;
      print_sample((const sensor_msgs_msg_dds__JointState_*)samples[i]);
      if (echo) {
        const dds_return_t rc = dds_write(echo, samples[i]);
        if (rc != DDS_RETCODE_OK) fail("dds_write of an echoed sample", rc);
      }
      ++received;
    }
    if (n > 0) {
      const dds_return_t rc = dds_return_loan(reader, samples, n);
      if (rc != DDS_RETCODE_OK) fail("dds_return_loan", rc);
    }
  }

  send_command(writer, o.node, rehab_msgs_msg_dds__LifecycleCommand_Constants_SHUTDOWN);
  const dds_return_t acked = dds_wait_for_acks(writer, DDS_SECS(5));
  if (acked != DDS_RETCODE_OK) fail("dds_wait_for_acks of the SHUTDOWN command", acked);
  if (echo) {
    const dds_return_t echo_acked = dds_wait_for_acks(echo, DDS_SECS(5));
    if (echo_acked != DDS_RETCODE_OK) fail("dds_wait_for_acks of the echoed samples", echo_acked);
  }
  const dds_return_t deleted = dds_delete(participant);
  if (deleted != DDS_RETCODE_OK) fail("dds_delete", deleted);
  return 0;
}
