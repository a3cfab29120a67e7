#!/usr/bin/env bash
# Makes the Docker base image docker/Dockerfile builds on, debian:bookworm-slim, on a machine
# that reaches no registry: debootstrap (--variant=minbase) from the Debian archive this
# machine's apt already uses, imported with `docker import`. The root file system is cached
# as a tar in $SKEIN_CACHE (default /var/cache/skein), so later runs take seconds. An image of
# that name already present is left alone; with a registry, `docker pull debian:bookworm-slim`
# does the same.
#   scripts/debian-base.sh [--image NAME] [--suite bookworm]
# Needs root, debootstrap and a running Docker engine. Exit 0 once the image exists.
set -euo pipefail
image=debian:bookworm-slim suite=bookworm
while [ $# -gt 0 ]; do
  case "$1" in
    --image) image=$2; shift 2 ;;
    --suite) suite=$2; shift 2 ;;
    -h|--help) sed -n '2,10p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "debian-base.sh: unknown argument '$1'" >&2; exit 2 ;;
  esac
done
docker image inspect "$image" >/dev/null 2>&1 && exit 0
command -v debootstrap >/dev/null || { echo "debian-base.sh: debootstrap is not installed (scripts/bootstrap.sh)" >&2; exit 3; }
cache=${SKEIN_CACHE:-/var/cache/skein}
tar="$cache/$suite-minbase.tar"
if [ ! -s "$tar" ]; then
  # The archive apt uses here (deb822 sources or a sources.list line), never a name of ours.
  mirror=$(sed -n 's/^URIs: *\([^ ]*\).*/\1/p' /etc/apt/sources.list.d/*.sources 2>/dev/null | grep -v security | head -1)
  [ -n "$mirror" ] || mirror=$(awk '$1 == "deb" && $0 !~ /security/ {print $2; exit}' /etc/apt/sources.list 2>/dev/null)
  [ -n "$mirror" ] || { echo "debian-base.sh: no Debian archive in this machine's apt sources" >&2; exit 3; }
  mkdir -p "$cache"
  root=$(mktemp -d "$cache/root.XXXXXX")
  trap 'rm -rf "$root"' EXIT
  echo "debian-base.sh: debootstrap $suite (minbase) from the archive apt uses, once; cached in $tar" >&2
  debootstrap --variant=minbase "$suite" "$root" "$mirror" >"$root.log" 2>&1 \
    || { tail -n 20 "$root.log" >&2; exit 3; }
  rm -f "$root.log"
  # Slim as Debian's own image: no apt lists, no docs, no man pages.
  rm -rf "$root"/var/lib/apt/lists/* "$root"/usr/share/doc/* "$root"/usr/share/man/* "$root"/var/cache/apt/*.bin
  tar -C "$root" -cf "$tar.tmp" . && mv "$tar.tmp" "$tar"
fi
docker import "$tar" "$image" >/dev/null
echo "debian-base.sh: $image imported from $tar" >&2
