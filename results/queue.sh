#!/usr/bin/env bash
# The long comparisons behind results/README.md, in priority order. Rerun it to go on: a finished run is
# skipped, a stopped one resumes from its last checkpoint (every run is resumable). Checkpoints are not
# committed, so a run stopped by the end of a session is trained again by the next one unless its machine
# kept them. Each command's output goes to results/<name>.compare.log.
#
#   [QUEUE_UNTIL=TIME] [QUEUE_SLOWDOWN=F] [QUEUE_SKIP_FINISHED=1] [QUEUE_CARRY=1] bash results/queue.sh [SNAPSHOT_DIR]
#
# QUEUE_UNTIL (anything `date -d` reads: "04:40", "+150 min"; a clock time already past today means tomorrow's) is
# when the machine will be gone. An item whose estimate (the minutes after its name, on a quiet 2-core machine, for
# the whole item) would end after it is skipped, and so is every later item with the same --out (it builds on the
# skipped one); shorter items further down still run. So the cores are not spent on runs that a session's end would
# throw away. An item stopped part-way (a session ended in it) resumes from its runs' checkpoints, so where
# `--pending` is asked (below) its estimate is cut to the largest part of its steps a run has left.
# An item whose runs have all finished (`bfc compare/sweep ... --pending` prints nothing) is never skipped: it
# only rewrites its report, and skipping it would skip every later item with its --out.
# QUEUE_SKIP_FINISHED=1 leaves such an item out altogether (its committed report stands, and the later items with
# its --out still run): the 22 finished items took 11 minutes at the start of the 2026-12-18 session to re-check
# every run and redraw every report, against some 10 s each for `--pending`. Leave it unset after a change to
# the reports' code, so that every report is redrawn.
# QUEUE_SLOWDOWN (default 1) multiplies every estimate: this machine's speed changes between sessions (angle
# seed 1 ran at 5-7 s per PPO iteration on 2026-12-17, where seed 0 had run at 3.9 s, with the same code and
# nothing else running), so time one iteration of a running item against its estimate and pass the ratio. Each
# item's `end` line gives its wall time as a multiple of its (unscaled) estimate: the factor the last session measured.
# QUEUE_CARRY=1 (with QUEUE_UNTIL) is for a machine whose files outlive the session (this one's did for days): every
# command gets `--stop-at` the deadline, so its trainings checkpoint and stop just before it (`bfc train` exits 75),
# and an item that would not end in time starts anyway, unless the deadline is under QUEUE_CARRY_MIN (default 10)
# minutes away. The first item stopped so ends the queue ("carry" line); the next session's queue, on this machine,
# resumes it from those checkpoints. On a fresh machine its runs start again, as without QUEUE_CARRY. Items that
# would not end are then still started, so none is skipped for being longer than a session.
# QUEUE_FOLLOW=1 makes a running queue take up new commits, so that an item is added by committing it: before
# each item (when no command of the queue runs), a checkout whose HEAD is no longer the snapshot's commit gets a new
# snapshot of HEAD (SNAPSHOT_DIR-<commit>; the old one goes if the queue made it) and the queue starts over from
# HEAD's results/queue.sh with the same deadline and settings ("follow" line). Finished items are then checked
# again (with QUEUE_SKIP_FINISHED=1, about 2 minutes for the whole queue). A HEAD whose queue.sh bash cannot parse
# is not followed. Every commit counts, results too: commit a batch of them, not file by file.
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
_snapshot() {  # _snapshot DIR COMMIT: the code a queue trains from, archived into DIR; COMMIT written last
  (set -o pipefail; mkdir -p "$1" && git -C "$repo" archive "$2" bfc specs robots pyproject.toml | tar x -C "$1") &&
    echo "$2" > "$1/COMMIT"
}
if [ ! -d "$snap/bfc" ]; then
  _snapshot "$snap" "$(git -C "$repo" rev-parse HEAD)"
fi
if [ ! -x "$py" ]; then
  echo "queue.sh: $py does not exist; run \`make setup\` in $repo first" >&2
  exit 2
fi
echo "== snapshot $snap of $(cat "$snap/COMMIT" 2>/dev/null || echo 'unknown commit')"

until_epoch=""
if [ -n "${QUEUE_UNTIL:-}" ]; then
  if ! until_epoch=$(date -d "$QUEUE_UNTIL" +%s 2>/dev/null); then
    echo "queue.sh: QUEUE_UNTIL='$QUEUE_UNTIL' is not a time date -d reads; give e.g. QUEUE_UNTIL=04:40 or '+150 min'" >&2
    exit 2
  fi
  if [ "$until_epoch" -le "$(date +%s)" ]; then
    # A clock time already past today ("01:05" given at 22:15) means tomorrow's, as for at(1): a deadline in the
    # past would skip every unfinished item.
    if ! until_epoch=$(date -d "tomorrow $QUEUE_UNTIL" +%s 2>/dev/null) || [ "$until_epoch" -le "$(date +%s)" ]; then
      echo "queue.sh: QUEUE_UNTIL='$QUEUE_UNTIL' is in the past; give a time to come, e.g. QUEUE_UNTIL=04:40 or '+150 min'" >&2
      exit 2
    fi
  fi
  echo "== items must end by $(date -d "@$until_epoch" -Is)"
fi
slowdown=${QUEUE_SLOWDOWN:-1}
if ! [[ "$slowdown" =~ ^[0-9]*\.?[0-9]+$ ]] || ! awk -v f="$slowdown" 'BEGIN { exit !(f > 0) }'; then
  echo "queue.sh: QUEUE_SLOWDOWN='$slowdown' is not a positive number; give e.g. QUEUE_SLOWDOWN=1.8" >&2
  exit 2
fi
_zero_or_one() {  # _zero_or_one NAME DOES: exit 2 unless the variable NAME is unset, 0 or 1 (DOES: what 1 does)
  case "${!1:-0}" in
    0 | 1) ;;
    *) echo "queue.sh: $1='${!1}' is neither 0 nor 1; give $1=1 to $2" >&2
       exit 2;;
  esac
}
_zero_or_one QUEUE_SKIP_FINISHED "skip finished items"
_zero_or_one QUEUE_CARRY "stop trainings at the deadline"
carry=${QUEUE_CARRY:-0}
if [ "$carry" = 1 ] && [ -z "$until_epoch" ]; then
  echo "queue.sh: QUEUE_CARRY=1 needs QUEUE_UNTIL, the deadline its trainings stop at; give e.g. QUEUE_UNTIL=04:40" >&2
  exit 2
fi
carry_min=${QUEUE_CARRY_MIN:-10}
if ! [[ "$carry_min" =~ ^[0-9]+$ ]]; then
  echo "queue.sh: QUEUE_CARRY_MIN='$carry_min' is not a whole number of minutes; give e.g. QUEUE_CARRY_MIN=10" >&2
  exit 2
fi
_zero_or_one QUEUE_FOLLOW "take up new commits between items"
# The commit the queue's items come from: the snapshot's, or (a snapshot made by hand) the checkout's HEAD now.
queue_commit=$(cat "$snap/COMMIT" 2>/dev/null || git -C "$repo" rev-parse HEAD 2>/dev/null || echo unknown)
carried=""  # the item stopped for the deadline (QUEUE_CARRY=1): nothing starts after it
skipped_outs=" "

_pending() {  # _pending BFC-ARGS...: print what `--pending` says is left (nothing: every run done); fails if it fails
  (cd "$snap" && PYTHONPATH="$snap" "$py" -m bfc.cli "$@" --pending 2>/dev/null)
}

_part_left() {  # _part_left PENDING-LINES: the largest part of its steps a pending run has left (0-1; 1 if unknown)
  # A line reads "<variant>/seed_<k>: interrupted, resumes at 3686400 of 14745600 steps" (the step of its newest
  # checkpoint, 0 on a machine that lost them) or "...: missing". An item's runs train side by side, so its slowest
  # run sets its time.
  printf '%s\n' "$1" | awk '
    / of [0-9]+ steps$/ { total = $(NF - 1); f = total > 0 ? 1 - $(NF - 3) / total : 1; if (f > m) m = f; next }
    NF { m = 1 }
    END { if (m > 1) m = 1; printf "%.4f\n", m }'
}

_ceil_minutes() {  # _ceil_minutes M F: ceil(M x F)
  awk -v m="$1" -v f="$2" 'BEGIN { x = m * f; c = int(x); if (c < x) c++; print c }'
}

_follow() {  # between items, with QUEUE_FOLLOW=1: exec HEAD's queue.sh on a snapshot of HEAD if the checkout moved on
  [ "${QUEUE_FOLLOW:-0}" = 1 ] || return 0
  local head next script
  head=$(git -C "$repo" rev-parse HEAD 2>/dev/null) || return 0
  [ "$head" = "$queue_commit" ] && return 0
  if [ -n "$until_epoch" ] && [ "$(date +%s)" -ge "$until_epoch" ]; then
    return 0  # past the deadline nothing more starts, so there is nothing to follow for
  fi
  script=$(mktemp "${TMPDIR:-/tmp}/bfc-queue-XXXXXX.sh")
  if ! git -C "$repo" show "$head:results/queue.sh" > "$script" 2>/dev/null || ! bash -n "$script" 2>/dev/null; then
    echo "== $(date -Is) not following $head: its results/queue.sh is missing or does not parse; going on with $queue_commit"
    queue_commit=$head  # say it once, not before every item
    rm -f "$script"
    return 0
  fi
  next="${snap%/}-${head:0:12}"
  if [ "$(cat "$next/COMMIT" 2>/dev/null)" != "$head" ] && ! _snapshot "$next" "$head"; then
    echo "== $(date -Is) not following $head: its snapshot $next could not be made; going on with $queue_commit"
    queue_commit=$head
    rm -f "$script"
    return 0
  fi
  echo "== $(date -Is) follow $head: the checkout moved on from $queue_commit; the queue starts over from its results/queue.sh on $next"
  # Only a snapshot this script made (it wrote COMMIT) is removed; no command runs from it between items.
  [ -f "$snap/COMMIT" ] && rm -rf "$snap"
  [ -n "$until_epoch" ] && export QUEUE_UNTIL="@$until_epoch"  # the same deadline, not "+150 min" from now
  export BFC_REPO="$repo" QUEUE_SLOWDOWN="$slowdown" QUEUE_CARRY="$carry" QUEUE_CARRY_MIN="$carry_min"
  exec bash "$script" "$next"
}

run() {  # run NAME MINUTES BFC-ARGS...: one bfc command from the snapshot, logged to results/NAME.compare.log
  local name=$1 quiet=$2 minutes part=1 left asked=no
  minutes=$(_ceil_minutes "$quiet" "$slowdown")
  shift 2
  local out_dir="" prev=""
  for arg in "$@"; do
    [ "$prev" = "--out" ] && out_dir=$arg
    prev=$arg
  done
  if [ -n "$carried" ]; then
    echo "== $(date -Is) skip $name: $carried stopped for the deadline"
    return
  fi
  _follow
  if [[ "$skipped_outs" == *" $out_dir "* ]]; then
    echo "== $(date -Is) skip $name: it builds on a skipped item with the same --out"
    return
  fi
  # `--pending` (some seconds an item) is asked only where its answer changes something: with
  # QUEUE_SKIP_FINISHED=1, and where a deadline would skip the item at its whole estimate. A failing check (e.g. a
  # snapshot older than --pending) counts as every run left.
  if [ "${QUEUE_SKIP_FINISHED:-0}" = 1 ] || { [ -n "$until_epoch" ] && [ $(($(date +%s) + minutes * 60)) -gt "$until_epoch" ]; }; then
    asked=yes
    left=$(_pending "$@") || left="(the --pending check failed)"
  fi
  if [ "$asked" = yes ] && [ -z "$left" ]; then
    if [ "${QUEUE_SKIP_FINISHED:-0}" = 1 ]; then
      echo "== $(date -Is) skip $name: every run has finished (QUEUE_SKIP_FINISHED=1 keeps its report as it is)"
      return
    fi
    # An item whose runs have all finished only rewrites its report, so the deadline does not apply to it (nor,
    # through skipped_outs, to the later items that build on it).
    echo "== $(date -Is) $name: every run has finished, so it runs despite the deadline (it only reports)"
  else
    if [ "$asked" = yes ]; then
      # An item stopped part-way resumes from its runs' checkpoints: estimate only the part of the steps left.
      part=$(_part_left "$left")
      quiet=$(awk -v m="$quiet" -v p="$part" 'BEGIN { print m * p }')
      minutes=$(_ceil_minutes "$quiet" "$slowdown")
    fi
    if [ -n "$until_epoch" ] && [ $(($(date +%s) + minutes * 60)) -gt "$until_epoch" ]; then
      local away=$(( (until_epoch - $(date +%s)) / 60 ))
      if [ "$carry" = 0 ]; then
        echo "== $(date -Is) skip $name: about $minutes min, and the deadline is $away min away"
        skipped_outs+="$out_dir "
        return
      elif [ "$away" -lt "$carry_min" ]; then
        echo "== $(date -Is) skip $name: the deadline is $away min away, under QUEUE_CARRY_MIN=$carry_min"
        return
      fi
    fi
  fi
  local stop_at=()
  [ "$carry" = 1 ] && stop_at=(--stop-at "$(date -d "@$until_epoch" -Iseconds)")
  local resumed=""
  if awk -v p="$part" 'BEGIN { exit !(p < 1) }'; then
    resumed=", $(awk -v p="$part" 'BEGIN { printf "%.0f", p * 100 }')% of its steps left"
  fi
  echo "== $(date -Is) start $name (about $minutes min$resumed)"
  local started
  started=$(date +%s)
  (cd "$snap" && OMP_NUM_THREADS=1 PYTHONPATH="$snap" "$py" -m bfc.cli "$@" ${stop_at[@]+"${stop_at[@]}"}) > "$repo/results/$name.compare.log" 2>&1
  local rc=$?  # before the echo: its $(date) would reset $?
  if [ "$carry" = 1 ] && [ "$rc" = 75 ]; then  # bfc's exit code for trainings stopped by --stop-at
    carried=$name
    echo "== $(date -Is) carry $name after $(( ($(date +%s) - started) / 60 )) min: its trainings stopped for the deadline at their last checkpoints; the queue run again on this machine resumes them"
    return
  fi
  # The ratio to the quiet-machine estimate (of the part that was left) is the next session's QUEUE_SLOWDOWN.
  awk -v now="$(date -Is)" -v name="$name" -v rc="$rc" -v s=$(($(date +%s) - started)) -v m="$quiet" \
    'BEGIN { printf "== %s end %s (exit %d) after %d min, ", now, name, rc, s / 60
             if (m > 0) printf "%.2f x its quiet-machine estimate of %.0f min\n", s / 60 / m, m
             else print "against an estimate of 0 min (every run was at its last step)" }'
}

# Every --out goes through the snapshot's results/, a link to the checkout's: the commands then name their output
# results/... as a reader at the repository root would type it, and that is what each report.md and summary.json
# records (with "$repo/results" they recorded this machine's absolute path, so every rerun rewrote them).
if [ -L "$snap/results" ] || [ ! -e "$snap/results" ]; then
  ln -sfn "$repo/results" "$snap/results"
else
  echo "queue.sh: $snap/results exists and is not a link; the snapshot's results/ must link to $repo/results" >&2
  exit 2
fi
out="results"
# Issue 15: the Go1 at the CPU recipe's budget (14.7M steps; a vanilla/exponential pair side by side takes 80-95 min
# on the velocity and angle tasks, 108-113 min on jump; not the task's doing: jump's PPO updates, which do not
# depend on the task, were slower by as much, so that session's machine was). One seed per item: a pair is
# what two cores finish together.
run go1-velocity-cpu-seeds 95 compare specs/go1/velocity-exp.yaml --seeds 0-2 --variants vanilla,exponential --jobs 2 --out "$out/go1/velocity-cpu"
run go1-angle-seed0 95 compare specs/go1/angle-exp.yaml --seeds 0 --variants vanilla,exponential --jobs 2 --out "$out/go1/angle"
run go1-jump-seed0 120 compare specs/go1/jump-exp.yaml --seeds 0 --variants vanilla,exponential --jobs 2 --out "$out/go1/jump"
run go1-angle-seed1 95 compare specs/go1/angle-exp.yaml --seeds 0-1 --variants vanilla,exponential --jobs 2 --out "$out/go1/angle"
run go1-jump-seed1 120 compare specs/go1/jump-exp.yaml --seeds 0-1 --variants vanilla,exponential --jobs 2 --out "$out/go1/jump"
# Issue 16: continuous CartPole as the paper ran it (TD3, 100k steps; 24-48 min per run two at a time, as fast as
# the machine is that day). The compare runs seed by seed, so the second item only adds seeds. The exponential
# barrier's a was chosen by the one-seed screen below: at a = 1 the policies learned little
# (results/cartpole-continuous-a1, the first comparison, seeds 0-1: eval return 66 and 125 against vanilla's 498),
# a = 0.1 no better, a = 0.01 return 419. The quadratic arm keeps a = 1 through its own spec (--arm), so its seeds
# 0-1 of the first comparison, copied here, are reused; so is the screen's a = 0.01 seed 0, the exponential arm's
# seed 0. The vanilla runs are trained again: their lock records the spec's barrier, whose a changed. The vanilla
# runs of results/cartpole-continuous-phi40 are not reused: they were trained with phi = 40 deg (see its README).
run cartpole-continuous-exp-screen 35 sweep specs/cartpole/continuous-exponential.yaml --param delta.a=0.01,0.1 --seeds 0 --jobs 2 --out "$out/cartpole-continuous-screen/exponential"
run cartpole-continuous-seeds012 120 compare specs/cartpole/continuous-exponential.yaml --seeds 0-2 --variants vanilla,quadratic,exponential --arm quadratic=specs/cartpole/continuous-quadratic.yaml --jobs 2 --out "$out/cartpole-continuous"
run cartpole-continuous-seeds34 120 compare specs/cartpole/continuous-exponential.yaml --seeds 0-4 --variants vanilla,quadratic,exponential --arm quadratic=specs/cartpole/continuous-quadratic.yaml --jobs 2 --out "$out/cartpole-continuous"
# Issue 16: the delta screen on HalfCheetah with TD3 (2 seeds, 60k steps, about 15-25 min per run; one
# exponential a per item, so that an item fits what is left of a session).
run halfcheetah-screen-vanilla 25 compare results/halfcheetah-screen/screened-exp.yaml --seeds 0-1 --variants vanilla --timesteps 60000 --jobs 2 --out "$out/halfcheetah-screen/vanilla"
run halfcheetah-screen-exp-a0.003 50 sweep results/halfcheetah-screen/screened-exp.yaml --param delta.a=0.003 --param hdot=analytic,difference --param weight=1 --seeds 0-1 --timesteps 60000 --jobs 2 --out "$out/halfcheetah-screen/exponential-a0.003"
run halfcheetah-screen-exp-a0.01 50 sweep results/halfcheetah-screen/screened-exp.yaml --param delta.a=0.01 --param hdot=analytic,difference --param weight=1 --seeds 0-1 --timesteps 60000 --jobs 2 --out "$out/halfcheetah-screen/exponential-a0.01"
run halfcheetah-screen-exp-a0.03 50 sweep results/halfcheetah-screen/screened-exp.yaml --param delta.a=0.03 --param hdot=analytic,difference --param weight=1 --seeds 0-1 --timesteps 60000 --jobs 2 --out "$out/halfcheetah-screen/exponential-a0.03"
run halfcheetah-screen-quad 50 sweep results/halfcheetah-screen/screened-quad.yaml --param delta.a=0.01,0.03 --param hdot=difference --param weight=1 --seeds 0-1 --timesteps 60000 --jobs 2 --out "$out/halfcheetah-screen/quadratic"
run halfcheetah-screen-auto 25 sweep results/halfcheetah-screen/screened-exp.yaml --param weight=auto --param hdot=difference --seeds 0-1 --timesteps 60000 --jobs 2 --out "$out/halfcheetah-screen/auto"
# Issue 16: PPO on the batched walkers at a budget where vanilla plateaus (10M steps), with the 10M recipe of
# specs/walkers/ppo-10m (128 envs x 32 steps, 5 epochs of 4 mini-batches). Each recipe's probe, vanilla seed 0,
# is that comparison's vanilla seed 0 (results/walkers-ppo-10m/README.md). HalfCheetah's probe ran at 1.4-1.6 s
# an update as a third process beside two CartPole runs (74 min for 10M steps; two at a time alone, about 45-50
# min) and plateaued near 5,400 from 5M steps on. Ant's updates take 3-3.5 s as a third process (its contacts
# make the physics about 3x slower), so about 105 min two at a time.
# Two new runs per item, what two cores finish together: each item is a seeds-by-variants rectangle of the plan
# of which exactly two runs are not done yet (seed 0: the shaped pair; then vanilla and exponential of a seed,
# or the quadratic runs of two seeds). The last item of each walker is the whole comparison, so its report
# covers every run.
run halfcheetah-ppo10m-seed0 55 compare specs/walkers/ppo-10m/halfcheetah-exp.yaml --seeds 0 --variants vanilla,quadratic,exponential --jobs 2 --out "$out/walkers-ppo-10m/halfcheetah"
run halfcheetah-ppo10m-seed1-ve 55 compare specs/walkers/ppo-10m/halfcheetah-exp.yaml --seeds 0-1 --variants vanilla,exponential --jobs 2 --out "$out/walkers-ppo-10m/halfcheetah"
run halfcheetah-ppo10m-seed12-q 55 compare specs/walkers/ppo-10m/halfcheetah-exp.yaml --seeds 0-2 --variants quadratic --jobs 2 --out "$out/walkers-ppo-10m/halfcheetah"
run halfcheetah-ppo10m-seed2-ve 55 compare specs/walkers/ppo-10m/halfcheetah-exp.yaml --seeds 0-2 --variants vanilla,exponential --jobs 2 --out "$out/walkers-ppo-10m/halfcheetah"
run halfcheetah-ppo10m-seed3-ve 55 compare specs/walkers/ppo-10m/halfcheetah-exp.yaml --seeds 0-3 --variants vanilla,exponential --jobs 2 --out "$out/walkers-ppo-10m/halfcheetah"
run halfcheetah-ppo10m-seed34-q 55 compare specs/walkers/ppo-10m/halfcheetah-exp.yaml --seeds 0-4 --variants quadratic --jobs 2 --out "$out/walkers-ppo-10m/halfcheetah"
run halfcheetah-ppo10m-seed4 55 compare specs/walkers/ppo-10m/halfcheetah-exp.yaml --seeds 0-4 --variants vanilla,quadratic,exponential --jobs 2 --out "$out/walkers-ppo-10m/halfcheetah"
# Issue 16 asks for 5 seeds behind every claim row; the Go1 energy row (velocity task) has 3. One seed a pair, as
# for the Go1 items above (76-97 min a run two at a time).
run go1-velocity-cpu-seed3 95 compare specs/go1/velocity-exp.yaml --seeds 0-3 --variants vanilla,exponential --jobs 2 --out "$out/go1/velocity-cpu"
run go1-velocity-cpu-seed4 95 compare specs/go1/velocity-exp.yaml --seeds 0-4 --variants vanilla,exponential --jobs 2 --out "$out/go1/velocity-cpu"
# Issue 16: the TD3 confirmation on HalfCheetah: vanilla and the screen's best exponential and quadratic barriers
# (the defaults of specs/walkers/halfcheetah-{exp,quad}.yaml, chosen by results/halfcheetah-screen), 5 seeds at 150k
# steps; each kernel from its own spec (--arm, on the items with quadratic runs), so each at its own delta. About 55
# min a run two at a time (the 60k screen runs took 18-32 min). Two new runs per item, as for PPO; the last one
# trains the fifth quadratic seed alone and reports the whole comparison.
run halfcheetah-td3-150k-seed0-ve 55 compare specs/walkers/halfcheetah-exp.yaml --seeds 0 --variants vanilla,exponential --timesteps 150000 --jobs 2 --out "$out/halfcheetah-td3-150k"
run halfcheetah-td3-150k-seed01-q 55 compare specs/walkers/halfcheetah-exp.yaml --seeds 0-1 --variants quadratic --arm quadratic=specs/walkers/halfcheetah-quad.yaml --timesteps 150000 --jobs 2 --out "$out/halfcheetah-td3-150k"
run halfcheetah-td3-150k-seed1-ve 55 compare specs/walkers/halfcheetah-exp.yaml --seeds 0-1 --variants vanilla,exponential --timesteps 150000 --jobs 2 --out "$out/halfcheetah-td3-150k"
run halfcheetah-td3-150k-seed2-ve 55 compare specs/walkers/halfcheetah-exp.yaml --seeds 0-2 --variants vanilla,exponential --timesteps 150000 --jobs 2 --out "$out/halfcheetah-td3-150k"
run halfcheetah-td3-150k-seed23-q 55 compare specs/walkers/halfcheetah-exp.yaml --seeds 0-3 --variants quadratic --arm quadratic=specs/walkers/halfcheetah-quad.yaml --timesteps 150000 --jobs 2 --out "$out/halfcheetah-td3-150k"
run halfcheetah-td3-150k-seed3-ve 55 compare specs/walkers/halfcheetah-exp.yaml --seeds 0-3 --variants vanilla,exponential --timesteps 150000 --jobs 2 --out "$out/halfcheetah-td3-150k"
run halfcheetah-td3-150k-seed4-ve 55 compare specs/walkers/halfcheetah-exp.yaml --seeds 0-4 --variants vanilla,exponential --timesteps 150000 --jobs 2 --out "$out/halfcheetah-td3-150k"
run halfcheetah-td3-150k-seed4 55 compare specs/walkers/halfcheetah-exp.yaml --seeds 0-4 --variants vanilla,quadratic,exponential --arm quadratic=specs/walkers/halfcheetah-quad.yaml --timesteps 150000 --jobs 2 --out "$out/halfcheetah-td3-150k"
# The HalfCheetah screen varied only a, at b = 10; there the barrier's eval return is 33-36 (exponential, a = 0.01)
# against a task return of 5,100-8,100 at 150k steps, and the cheetahs spend 40-86% of their eval steps with a joint
# past its bound, by up to 0.16-0.19 rad (results/halfcheetah-td3-150k). At 0.19 rad past, b = 10 charges
# a (e^(0.19 b) - 1) = 0.06 a step (a = 0.01); b = 20, 0.44; b = 40, 20: against a task reward of 5-8 a step. The
# pick's a and rate at b in {20, 40}, as the a screen ran (2 seeds, 60k steps; b = 10 is its point already), ~50 min.
# It took 30 min on 2026-12-24; both returned less than b = 10 and vanilla (results/halfcheetah-screen/screen.md).
run halfcheetah-screen-exp-b 50 sweep results/halfcheetah-screen/screened-exp.yaml --param delta.a=0.01 --param delta.b=20,40 --param hdot=difference --param weight=1 --seeds 0-1 --timesteps 60000 --jobs 2 --out "$out/halfcheetah-screen/exponential-b"
# Ant at 10M steps with PPO: the 10M recipe and the pairs of the HalfCheetah PPO items above.
# From seed 2 on, each item reports over all three variants (--report-variants): an item that trains one or two
# of them reported only those (seed12-q's report was quadratic against itself), and was redrawn by hand.
run ant-ppo10m-seed0 105 compare specs/walkers/ppo-10m/ant-exp.yaml --seeds 0 --variants vanilla,quadratic,exponential --jobs 2 --out "$out/walkers-ppo-10m/ant"
run ant-ppo10m-seed1-ve 105 compare specs/walkers/ppo-10m/ant-exp.yaml --seeds 0-1 --variants vanilla,exponential --jobs 2 --out "$out/walkers-ppo-10m/ant"
run ant-ppo10m-seed12-q 105 compare specs/walkers/ppo-10m/ant-exp.yaml --seeds 0-2 --variants quadratic --jobs 2 --out "$out/walkers-ppo-10m/ant"
run ant-ppo10m-seed2-ve 105 compare specs/walkers/ppo-10m/ant-exp.yaml --seeds 0-2 --variants vanilla,exponential --report-variants vanilla,quadratic,exponential --jobs 2 --out "$out/walkers-ppo-10m/ant"
run ant-ppo10m-seed3-ve 105 compare specs/walkers/ppo-10m/ant-exp.yaml --seeds 0-3 --variants vanilla,exponential --report-variants vanilla,quadratic,exponential --jobs 2 --out "$out/walkers-ppo-10m/ant"
run ant-ppo10m-seed34-q 105 compare specs/walkers/ppo-10m/ant-exp.yaml --seeds 0-4 --variants quadratic --report-variants vanilla,quadratic,exponential --jobs 2 --out "$out/walkers-ppo-10m/ant"
run ant-ppo10m-seed4 105 compare specs/walkers/ppo-10m/ant-exp.yaml --seeds 0-4 --variants vanilla,quadratic,exponential --jobs 2 --out "$out/walkers-ppo-10m/ant"
# The same screen on Ant, at 150k steps: at 60k vanilla Ant had barely started (return 239 +- 216, 0.48 m/s,
# results/ant-screen/vanilla), so 60k could not rank delta. TD3 on Ant runs at 40-45 steps/s here, so a point
# (2 seeds side by side) takes about 65 min; one point per item, so that an item fits what is left of a
# session after a Go1 pair. The vanilla item extends the 60k runs from their checkpoints where this machine
# still has them (about 40 min), else trains them again. Order: the most promising points first (the paper's
# method with the unbiased rate), the analytic ones last.
run ant-screen-vanilla 65 compare specs/walkers/ant-exp.yaml --seeds 0-1 --variants vanilla --timesteps 150000 --jobs 2 --out "$out/ant-screen/vanilla"
run ant-screen-auto 65 sweep specs/walkers/ant-exp.yaml --param weight=auto --param hdot=difference --seeds 0-1 --timesteps 150000 --jobs 2 --out "$out/ant-screen/auto"
run ant-screen-exp-a0.01-difference 65 sweep specs/walkers/ant-exp.yaml --param delta.a=0.01 --param hdot=difference --param weight=1 --seeds 0-1 --timesteps 150000 --jobs 2 --out "$out/ant-screen/exponential-a0.01-difference"
run ant-screen-exp-a0.003-difference 65 sweep specs/walkers/ant-exp.yaml --param delta.a=0.003 --param hdot=difference --param weight=1 --seeds 0-1 --timesteps 150000 --jobs 2 --out "$out/ant-screen/exponential-a0.003-difference"
run ant-screen-exp-a0.03-difference 65 sweep specs/walkers/ant-exp.yaml --param delta.a=0.03 --param hdot=difference --param weight=1 --seeds 0-1 --timesteps 150000 --jobs 2 --out "$out/ant-screen/exponential-a0.03-difference"
run ant-screen-quad-a0.01 65 sweep specs/walkers/ant-quad.yaml --param delta.a=0.01 --param hdot=difference --param weight=1 --seeds 0-1 --timesteps 150000 --jobs 2 --out "$out/ant-screen/quadratic-a0.01"
run ant-screen-quad-a0.03 65 sweep specs/walkers/ant-quad.yaml --param delta.a=0.03 --param hdot=difference --param weight=1 --seeds 0-1 --timesteps 150000 --jobs 2 --out "$out/ant-screen/quadratic-a0.03"
run ant-screen-exp-a0.01-analytic 65 sweep specs/walkers/ant-exp.yaml --param delta.a=0.01 --param hdot=analytic --param weight=1 --seeds 0-1 --timesteps 150000 --jobs 2 --out "$out/ant-screen/exponential-a0.01-analytic"
run ant-screen-exp-a0.003-analytic 65 sweep specs/walkers/ant-exp.yaml --param delta.a=0.003 --param hdot=analytic --param weight=1 --seeds 0-1 --timesteps 150000 --jobs 2 --out "$out/ant-screen/exponential-a0.003-analytic"
run ant-screen-exp-a0.03-analytic 65 sweep specs/walkers/ant-exp.yaml --param delta.a=0.03 --param hdot=analytic --param weight=1 --seeds 0-1 --timesteps 150000 --jobs 2 --out "$out/ant-screen/exponential-a0.03-analytic"
# Last: the Go1 angle and jump tasks to 5 seeds (they have 2; the claim row's figure is the velocity task's).
run go1-angle-seed2 95 compare specs/go1/angle-exp.yaml --seeds 0-2 --variants vanilla,exponential --jobs 2 --out "$out/go1/angle"
run go1-angle-seed3 95 compare specs/go1/angle-exp.yaml --seeds 0-3 --variants vanilla,exponential --jobs 2 --out "$out/go1/angle"
run go1-angle-seed4 95 compare specs/go1/angle-exp.yaml --seeds 0-4 --variants vanilla,exponential --jobs 2 --out "$out/go1/angle"
run go1-jump-seed2 120 compare specs/go1/jump-exp.yaml --seeds 0-2 --variants vanilla,exponential --jobs 2 --out "$out/go1/jump"
run go1-jump-seed3 120 compare specs/go1/jump-exp.yaml --seeds 0-3 --variants vanilla,exponential --jobs 2 --out "$out/go1/jump"
run go1-jump-seed4 120 compare specs/go1/jump-exp.yaml --seeds 0-4 --variants vanilla,exponential --jobs 2 --out "$out/go1/jump"
# Not queued: PPO Humanoid at 10M steps. Its recipe exists (specs/walkers/ppo-10m/humanoid-*.yaml), but a run takes
# about 3.7 h here, past issue 16's 150 minutes a run (results/walkers-ppo-10m/README.md, "Humanoid").
