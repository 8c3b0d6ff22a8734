#!/usr/bin/env bash
# A real Slurm test of sharded studies: a one-node cluster on this machine (munged, slurmctld and
# slurmd on localhost, Debian's slurm-wlm and munge), a study submitted as a job array with
# `sbatch --array=0-3 --wait`, the shards merged with `dfstab merge`, and every merged file
# compared byte for byte with an unsharded run.
#
# Needs root and apt-get (it installs slurm-wlm and munge when missing); otherwise it prints one
# SKIP line saying why and exits 0. Idempotent: daemons it started before are stopped first, and
# its state lives in $SLURM_TEST_DIR (default /tmp/dfstab-slurm-test), recreated each run.
set -euo pipefail
cd "$(dirname "$0")/.."
repo=$(pwd)

if [ "$(id -u)" != 0 ]; then
  echo "slurm-test: SKIP: not root (installing slurm-wlm and munge and starting the daemons needs root)"
  exit 0
fi
if ! command -v apt-get >/dev/null 2>&1; then
  echo "slurm-test: SKIP: no apt-get on this machine (slurm-wlm and munge come from Debian's packages)"
  exit 0
fi

if ! command -v slurmctld >/dev/null 2>&1 || ! command -v munged >/dev/null 2>&1 || ! command -v sbatch >/dev/null 2>&1; then
  echo "slurm-test: installing slurm-wlm and munge"
  apt-get update -qq
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq slurm-wlm munge >/dev/null
fi

W=${SLURM_TEST_DIR:-/tmp/dfstab-slurm-test}
stop() {
  for p in slurmd slurmctld munged; do
    if [ -f "$W/$p.pid" ]; then
      pid=$(cat "$W/$p.pid" 2>/dev/null || true)
      if [ -n "$pid" ] && kill -0 "$pid" 2>/dev/null; then
        kill "$pid" 2>/dev/null || true
        for _ in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
      fi
      rm -f "$W/$p.pid"
    fi
  done
}
stop
rm -rf "$W"
mkdir -p "$W"/{state,spool,munge,run,out}
trap stop EXIT

# munge: a key of our own and a daemon on our own socket.
dd if=/dev/urandom of="$W/munge/munge.key" bs=1024 count=1 status=none
chown -R munge:munge "$W/munge" 2>/dev/null || true
chmod 700 "$W/munge"; chmod 400 "$W/munge/munge.key"
sock="$W/munge/munge.socket"
runuser -u munge -- /usr/sbin/munged --key-file="$W/munge/munge.key" --socket="$sock" \
  --pid-file="$W/munge/munged.pid" --log-file="$W/munge/munged.log" --seed-file="$W/munge/seed" --force
for _ in $(seq 50); do [ -f "$W/munge/munged.pid" ] && break; sleep 0.1; done
cp "$W/munge/munged.pid" "$W/munged.pid"

# A minimal slurm.conf for one node: this machine's CPUs and memory as slurmd -C reports them.
host=$(hostname -s)
node=$(slurmd -C | head -1 | sed "s/^NodeName=[^ ]*/NodeName=$host/")
cat > "$W/slurm.conf" <<CONF
ClusterName=dfstabtest
SlurmctldHost=$host(127.0.0.1)
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$sock
CredType=cred/munge
MpiDefault=none
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
StateSaveLocation=$W/state
SlurmdSpoolDir=$W/spool
SlurmctldPidFile=$W/slurmctld.pid
SlurmdPidFile=$W/slurmd.pid
SlurmctldLogFile=$W/slurmctld.log
SlurmdLogFile=$W/slurmd.log
SlurmctldPort=16817
SlurmdPort=16818
$node NodeAddr=127.0.0.1 State=UNKNOWN
PartitionName=test Nodes=ALL Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF="$W/slurm.conf"

echo "slurm-test: building dfstab"
# The build of the workspace's tests (which makes target/release/dfstab), not `cargo build -p
# dfstab-cli`: the CLI alone resolves its dependencies' features apart from the workspace's tests,
# so CI (this script, then scripts/test-all.sh) compiled the library twice in release.
cargo test --workspace --release --no-run -q
bin="$repo/target/release/dfstab"
study="$repo/examples/studies/small.toml"

echo "slurm-test: starting slurmctld and slurmd"
slurmctld -i -f "$SLURM_CONF"
slurmd -f "$SLURM_CONF"
for _ in $(seq 100); do
  if sinfo -h -o %T 2>/dev/null | grep -q -E '^(idle|mixed|allocated)'; then break; fi
  sleep 0.2
done
state=$(sinfo -h -o %T 2>/dev/null || true)
if ! echo "$state" | grep -q -E '^(idle|mixed|allocated)'; then
  echo "slurm-test: FAIL: the node did not come up (sinfo: '${state:-nothing}'); logs in $W"
  tail -5 "$W/slurmctld.log" "$W/slurmd.log" 2>/dev/null || true
  exit 1
fi

echo "slurm-test: unsharded run"
"$bin" study "$study" --out "$W/whole" --quiet >/dev/null

echo "slurm-test: sbatch --array=0-3 --wait"
( cd "$W/out" && DFSTAB="$bin" sbatch --array=0-3 --wait -o "$W/out/task-%a.out" \
    "$repo/examples/slurm/study.sbatch" "$study" "$W/sharded" )
ls "$W/sharded/shards" | sed 's/^/slurm-test:   /'
"$bin" merge "$W/sharded" >/dev/null

for f in cases.csv cases.parquet summary.json region-0.svg region-0.png region-1.svg region-1.png index.html; do
  cmp "$W/whole/$f" "$W/sharded/$f"
done
echo "slurm-test: PASS: 4 array tasks on a one-node Slurm cluster, merged, byte-identical to the unsharded run"
