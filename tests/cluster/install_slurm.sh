#!/usr/bin/env bash
# Installs Debian's SLURM (slurm-wlm: slurmctld, slurmd and the client commands) and
# munge for the single-node test cluster of tests/cluster (slurm_cluster.py starts
# the daemons itself: these machines have no systemd). Does nothing when they are
# installed already. Needs root and apt-get.
set -euo pipefail

missing=0
for cmd in slurmctld slurmd sbatch squeue scontrol munged munge; do
    command -v "$cmd" > /dev/null 2>&1 || missing=1
done
if [ "$missing" = 0 ]; then
    exit 0
fi
if [ "$(id -u)" != 0 ] || ! command -v apt-get > /dev/null 2>&1; then
    echo "install_slurm.sh: slurm-wlm and munge are missing, and this is not root on a" \
        "Debian-like machine: install them (apt-get install slurm-wlm munge)" >&2
    exit 1
fi
export DEBIAN_FRONTEND=noninteractive
apt-get update -qq
apt-get install -y -qq --no-install-recommends slurm-wlm munge > /dev/null
