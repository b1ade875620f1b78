#!/usr/bin/env bash
# The long comparisons behind results/README.md, in priority order. Rerun it to go on: a finished run is
# skipped, a stopped one resumes from its last checkpoint (every run is resumable), so a session that is cut off
# loses at most one checkpoint interval per run. Each command's output goes to results/<name>.compare.log.
#
#   bash results/queue.sh [SNAPSHOT_DIR]
#
# It trains from a snapshot of the committed code (git archive HEAD into SNAPSHOT_DIR, default
# /tmp/bfc-queue-snapshot, made once), so editing bfc/ while it runs does not change a batch half-way.
# Two runs at a time (--jobs 2), one thread each: the 2-core machine these results come from.
# BFC_REPO names the checkout when the script runs from a copy (bash reads a script as it goes, so a running
# queue should be a copy if results/queue.sh may be edited meanwhile).
set -u
repo=${BFC_REPO:-$(cd "$(dirname "$0")/.." && pwd)}
snap=${1:-/tmp/bfc-queue-snapshot}
py="$repo/.venv/bin/python"
if [ ! -d "$snap/bfc" ]; then
  mkdir -p "$snap" && git -C "$repo" archive HEAD bfc specs robots pyproject.toml | tar x -C "$snap"
  git -C "$repo" rev-parse HEAD > "$snap/COMMIT"
fi
if [ ! -x "$py" ]; then
  echo "queue.sh: $py does not exist; run \`make setup\` in $repo first" >&2
  exit 2
fi
echo "== snapshot $snap of $(cat "$snap/COMMIT" 2>/dev/null || echo 'unknown commit')"

run() {  # run NAME BFC-ARGS...: one bfc command from the snapshot, logged to results/NAME.compare.log
  local name=$1
  shift
  echo "== $(date -Is) start $name"
  (cd "$snap" && OMP_NUM_THREADS=1 PYTHONPATH="$snap" "$py" -m bfc.cli "$@") > "$repo/results/$name.compare.log" 2>&1
  local rc=$?  # before the echo: its $(date) would reset $?
  echo "== $(date -Is) end $name (exit $rc)"
}

out="$repo/results"
# Issue 15: the Go1 at the CPU recipe's budget (14.7M steps, about 78 min per run, two at a time).
run go1-velocity-cpu-seeds compare specs/go1/velocity-exp.yaml --seeds 0-2 --variants vanilla,exponential --jobs 2 --out "$out/go1/velocity-cpu"
run go1-angle compare specs/go1/angle-exp.yaml --seeds 0-1 --variants vanilla,exponential --jobs 2 --out "$out/go1/angle"
run go1-jump compare specs/go1/jump-exp.yaml --seeds 0-1 --variants vanilla,exponential --jobs 2 --out "$out/go1/jump"
# Issue 16: continuous CartPole as the paper ran it (TD3, 100k steps, about 25 min per run).
run cartpole-continuous compare specs/cartpole/continuous-exponential.yaml --seeds 0-4 --variants vanilla,quadratic,exponential --jobs 2 --out "$out/cartpole-continuous"
# Issue 16: the delta screen on HalfCheetah with TD3 (2 seeds, 60k steps, about 15-25 min per run).
run halfcheetah-screen-vanilla compare specs/walkers/halfcheetah-exp.yaml --seeds 0-1 --variants vanilla --timesteps 60000 --jobs 2 --out "$out/halfcheetah-screen/vanilla"
run halfcheetah-screen-exp sweep specs/walkers/halfcheetah-exp.yaml --param delta.a=0.003,0.01,0.03 --param hdot=analytic,difference --param weight=1 --seeds 0-1 --timesteps 60000 --jobs 2 --out "$out/halfcheetah-screen/exponential"
run halfcheetah-screen-quad sweep specs/walkers/halfcheetah-quad.yaml --param delta.a=0.01,0.03 --param hdot=difference --param weight=1 --seeds 0-1 --timesteps 60000 --jobs 2 --out "$out/halfcheetah-screen/quadratic"
run halfcheetah-screen-auto sweep specs/walkers/halfcheetah-exp.yaml --param weight=auto --param hdot=difference --seeds 0-1 --timesteps 60000 --jobs 2 --out "$out/halfcheetah-screen/auto"
# The same screen on Ant.
run ant-screen-vanilla compare specs/walkers/ant-exp.yaml --seeds 0-1 --variants vanilla --timesteps 60000 --jobs 2 --out "$out/ant-screen/vanilla"
run ant-screen-exp sweep specs/walkers/ant-exp.yaml --param delta.a=0.003,0.01,0.03 --param hdot=analytic,difference --param weight=1 --seeds 0-1 --timesteps 60000 --jobs 2 --out "$out/ant-screen/exponential"
run ant-screen-quad sweep specs/walkers/ant-quad.yaml --param delta.a=0.01,0.03 --param hdot=difference --param weight=1 --seeds 0-1 --timesteps 60000 --jobs 2 --out "$out/ant-screen/quadratic"
run ant-screen-auto sweep specs/walkers/ant-exp.yaml --param weight=auto --param hdot=difference --seeds 0-1 --timesteps 60000 --jobs 2 --out "$out/ant-screen/auto"
# Not queued: the TD3 confirmations (5 seeds at 150k steps of the screen's best exponential and quadratic: they
# depend on the screen) and the 10M-step PPO walkers (15 runs per walker; far beyond this machine, see README).
