/* A plain Cyclone DDS participant, as any DDS tool is, listing the topics and types that the
 * writers of a domain publish (the DCPSPublication built-in topic): what a ROS 2 tool sees
 * of a swarm. Prints each "topic type" pair once, sorted by the caller.
 *   dds_topics DOMAIN SECONDS
 * Refuses to run without CYCLONEDDS_URI (Cyclone's default would leave loopback). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <dds/dds.h>

int main(int argc, char** argv) {
  if (argc != 3) {
    fprintf(stderr, "usage: %s DOMAIN SECONDS\n", argv[0]);
    return 2;
  }
  if (!getenv("CYCLONEDDS_URI")) {
    fprintf(stderr, "error: CYCLONEDDS_URI is not set (the loopback configuration, dds/cyclonedds-loopback.xml)\n");
    return 2;
  }
  const dds_entity_t pp = dds_create_participant((dds_domainid_t)atoi(argv[1]), NULL, NULL);
  if (pp < 0) {
    fprintf(stderr, "error: dds_create_participant: %s\n", dds_strretcode(pp));
    return 3;
  }
  const dds_entity_t rd = dds_create_reader(pp, DDS_BUILTIN_TOPIC_DCPSPUBLICATION, NULL, NULL);
  if (rd < 0) {
    fprintf(stderr, "error: dds_create_reader: %s\n", dds_strretcode(rd));
    return 3;
  }
  enum { kMax = 4096 };
  static char seen[kMax][320];
  int n = 0;
  const dds_time_t end = dds_time() + DDS_SECS(atoi(argv[2]));
  while (dds_time() < end) {
    void* samples[64] = {NULL};
    dds_sample_info_t infos[64];
    const dds_return_t k = dds_take(rd, samples, infos, 64, 64);
    for (int i = 0; i < k; ++i) {
      if (!infos[i].valid_data) continue;
      const dds_builtintopic_endpoint_t* e = samples[i];
      char line[320];
      snprintf(line, sizeof line, "%s %s", e->topic_name, e->type_name);
      int known = 0;
      for (int j = 0; j < n && !known; ++j) known = strcmp(seen[j], line) == 0;
      if (!known && n < kMax) {
        strcpy(seen[n++], line);
        printf("%s\n", line);
        fflush(stdout);
      }
    }
    if (k > 0) dds_return_loan(rd, samples, k);
    dds_sleepfor(DDS_MSECS(50));
  }
  dds_delete(pp);
  return 0;
}
