# skein's runtime image, built FROM scratch: the programs, the shared libraries they load
# (staged by scripts/docker-swarm.sh from this machine's Debian packages) and the
# scenarios. No base image is pulled, so building needs no registry.
FROM scratch
COPY rootfs/ /
WORKDIR /skein
ENTRYPOINT ["/skein/bin/skein-agent"]
