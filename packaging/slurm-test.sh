#!/usr/bin/env bash
# The Slurm executor's test bed (issue 13): installs what is missing (Debian's slurm-wlm and munge
# among it), builds, and runs slurm_test, which starts a one-node cluster on this machine
# (packaging/cluster/one-node.sh: slurmctld + slurmd, this machine's cores), runs the sample and
# kermit with --executor slurm against the local executor, cancels a task with scancel, cancels a
# run, tries bad settings, and stops the cluster. Needs root (slurmd runs jobs as their user).
# packaging/test.sh runs the same test among all the others; this script runs only it.
set -euo pipefail
cd "$(dirname "$0")/.."
packaging/install-deps.sh
packaging/build.sh
cd "${BUILD_DIR:-build}"
ctest --output-on-failure -R '^slurm_test$' "$@"
