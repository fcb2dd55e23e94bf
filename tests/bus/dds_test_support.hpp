#pragma once
// Shared by the DDS bus tests and splatmap_dds_probe: the loopback-only Cyclone configuration,
// reliable readers, a bounded wait-and-take loop, and a wait for a writer's readers to match.
// No gtest here (the probe links none).

#include <dds/dds.h>

#include <chrono>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

namespace splatmap::test {

/// Loopback only: interface lo, no multicast, unicast peer 127.0.0.1 (ECOSYSTEM.md).
inline constexpr const char* kLoopbackDdsConfig =
    "<CycloneDDS><Domain Id=\"any\"><General><Interfaces><NetworkInterface name=\"lo\" "
    "multicast=\"false\"/></Interfaces><AllowMulticast>false</AllowMulticast>"
    "<MaxMessageSize>65500B</MaxMessageSize></General><Discovery>"
    "<ParticipantIndex>auto</ParticipantIndex><MaxAutoParticipantIndex>32"
    "</MaxAutoParticipantIndex><Peers><Peer Address=\"127.0.0.1\"/></Peers></Discovery>"
    "</Domain></CycloneDDS>";

/// Points this process (and the children it starts) at the loopback configuration; call before
/// the first participant is created.
inline void use_loopback_dds() { setenv("CYCLONEDDS_URI", kLoopbackDdsConfig, 1); }

/// A reliable reader on `topic_name`: KEEP_ALL when depth is 0, else KEEP_LAST depth;
/// TRANSIENT_LOCAL when `latched` (to receive what was written before it joined).
/// Returns a negative Cyclone return code on failure.
inline dds_entity_t create_reader(dds_entity_t participant, const dds_topic_descriptor_t* desc,
                                  const std::string& topic_name, bool latched, int depth) {
  const dds_entity_t topic =
      dds_create_topic(participant, desc, topic_name.c_str(), nullptr, nullptr);
  if (topic < 0) return topic;
  dds_qos_t* qos = dds_create_qos();
  dds_qset_reliability(qos, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
  if (depth == 0) {
    dds_qset_history(qos, DDS_HISTORY_KEEP_ALL, 0);
  } else {
    dds_qset_history(qos, DDS_HISTORY_KEEP_LAST, depth);
  }
  dds_qset_durability(qos, latched ? DDS_DURABILITY_TRANSIENT_LOCAL : DDS_DURABILITY_VOLATILE);
  const dds_entity_t reader = dds_create_reader(participant, topic, qos, nullptr);
  dds_delete_qos(qos);
  return reader;
}

/// Takes the samples of `reader` as they arrive and calls on_sample(const T&) for each one with
/// data (disposals and unregistrations are counted in *invalid when given), until done() is true
/// or timeout_s passes. Returns done().
template <class T, class OnSample, class Done>
bool take_until(dds_entity_t reader, double timeout_s, OnSample on_sample, Done done,
                int* invalid = nullptr) {
  const auto deadline =
      std::chrono::steady_clock::now() + std::chrono::duration_cast<std::chrono::nanoseconds>(
                                             std::chrono::duration<double>(timeout_s));
  const dds_entity_t waitset = dds_create_waitset(dds_get_participant(reader));
  const dds_entity_t cond = dds_create_readcondition(reader, DDS_ANY_STATE);
  dds_waitset_attach(waitset, cond, 0);
  constexpr int kBatch = 16;
  void* samples[kBatch] = {};
  dds_sample_info_t infos[kBatch];
  for (;;) {
    int32_t n = 0;
    while ((n = dds_take(reader, samples, infos, kBatch, kBatch)) > 0) {
      for (int32_t i = 0; i < n; ++i) {
        if (infos[i].valid_data) {
          on_sample(*static_cast<const T*>(samples[i]));
        } else if (invalid != nullptr) {
          ++*invalid;
        }
      }
      dds_return_loan(reader, samples, n);
    }
    const auto left = deadline - std::chrono::steady_clock::now();
    if (done() || left <= std::chrono::nanoseconds(0)) break;
    dds_waitset_wait(waitset, nullptr, 0,
                     std::chrono::duration_cast<std::chrono::nanoseconds>(left).count());
  }
  dds_delete(cond);
  dds_delete(waitset);
  return done();
}

/// Waits until some writer of this process on `topic_name` in `domain_id` has matched at least
/// `readers` readers (or timeout_s passes). Used when the writer belongs to code under test
/// (e.g. DdsBus) and a volatile reader in another process must be matched before writing.
inline bool wait_writer_matched(uint32_t domain_id, const std::string& topic_name, int readers,
                                double timeout_s) {
  const auto deadline =
      std::chrono::steady_clock::now() + std::chrono::duration_cast<std::chrono::nanoseconds>(
                                             std::chrono::duration<double>(timeout_s));
  for (;;) {
    dds_entity_t participants[16];
    const dds_return_t np = dds_lookup_participant(domain_id, participants, 16);
    for (dds_return_t p = 0; p < np && p < 16; ++p) {
      dds_entity_t children[64];
      const dds_return_t nc = dds_get_children(participants[p], children, 64);
      for (dds_return_t c = 0; c < nc && c < 64; ++c) {  // publishers, subscribers, topics
        dds_entity_t writers[64];
        const dds_return_t nw = dds_get_children(children[c], writers, 64);
        for (dds_return_t w = 0; w < nw && w < 64; ++w) {
          dds_publication_matched_status_t st{};
          if (dds_get_publication_matched_status(writers[w], &st) < 0) continue;  // a reader
          char name[256] = {};
          dds_get_name(dds_get_topic(writers[w]), name, sizeof(name));
          if (topic_name == name && static_cast<int>(st.current_count) >= readers) return true;
        }
      }
    }
    if (std::chrono::steady_clock::now() > deadline) return false;
    // Discovery runs on Cyclone's threads; re-check every 10 ms until the deadline.
    dds_sleepfor(DDS_MSECS(10));
  }
}

}  // namespace splatmap::test
