# skein built from source on Debian, in two stages:
#   build    Debian's build dependencies, CMake, the four programs (no tests, no benchmarks)
#   runtime  the programs, their runtime packages, the scenarios and the shipped Cyclone
#            configuration; skein-entrypoint starts skein-netem first when SKEIN_NETEM is set
#
#   docker build -f docker/Dockerfile -t skein:bookworm .       (from the repository's root)
#
# BASE: any Debian bookworm image; scripts/debian-base.sh makes debian:bookworm-slim where no
# registry is reachable. The RUN steps fetch packages from Debian's archive (build with
# --network host where the engine's own network has no route out).
ARG BASE=debian:bookworm-slim

FROM ${BASE} AS build
RUN apt-get update -qq \
 && apt-get install -y -qq --no-install-recommends \
      g++ make cmake pkg-config \
      libeigen3-dev libcli11-dev libyaml-cpp-dev nlohmann-json3-dev \
      cyclonedds-dev cyclonedds-tools libssl-dev libnetfilter-queue-dev libcpp-httplib-dev libzstd-dev liblz4-dev \
 && rm -rf /var/lib/apt/lists/*
WORKDIR /src
COPY . .
RUN cmake -S . -B /build -DCMAKE_BUILD_TYPE=Release -DSKEIN_BUILD_TESTS=OFF -DSKEIN_BUILD_BENCH=OFF >/dev/null \
 && cmake --build /build -j"$(nproc)" --target skein skein-agent skein-monitor skein-relay skein-netem

FROM ${BASE} AS runtime
RUN apt-get update -qq \
 && apt-get install -y -qq --no-install-recommends \
      libddsc0debian libyaml-cpp0.7 libssl3 libnetfilter-queue1 libcpp-httplib0.11 libzstd1 liblz4-1 iptables \
 && rm -rf /var/lib/apt/lists/*
COPY --from=build /build/bin/skein /build/bin/skein-agent /build/bin/skein-monitor /build/bin/skein-relay /build/bin/skein-netem \
                  /build/bin/cyclonedds-loopback.xml /skein/bin/
COPY scenarios /skein/scenarios
COPY docker/entrypoint.sh /usr/local/bin/skein-entrypoint
ENV PATH=/skein/bin:$PATH
WORKDIR /skein
# Healthy once the process has joined its swarm (--ready-file, written by skein-agent and
# skein-monitor when their DDS endpoints exist and their presence is announced).
HEALTHCHECK --interval=1s --timeout=2s --start-period=60s --retries=3 CMD test -e /tmp/skein.ready
ENTRYPOINT ["skein-entrypoint"]
CMD ["skein-agent", "--help"]
