#!/usr/bin/env bash
# `make demo` (docs/demo.md): a whole simulated session end to end, on one machine, loopback only.
#   1. replay the bundled trunk recording through CEAC and CCC (a quick check of the control core)
#   2. start the simulated study in the background: ceac launch deploy/sim_study.yaml
#      (tracker, controller --sim, task server --headless, simulated participant, logger)
#   3. ceac session --sim: the demo protocol, performed by the simulated participant
#   4. stop the services, 5. ceac export the recording, 6. ceac report (figures in PNG, SVG and
#   PDF), 7. ceac whatif: CEAC (the recorded law) and CCC on the recorded trunk, open loop,
#   8. print where things are.
# Usage: deploy/demo.sh [--secure] [BUILD_DIR]   (run from anywhere; outputs in runs/demo/)
#   --secure: the study with DDS-Security (docs/security.md): a throw-away lab made by
#   `ceac security init runs/demo/security`, every process on its role's identity
#   (`make demo-secure`).
# Environment: CEAC_DEMO_DOMAIN (DDS domain, default 90).
set -euo pipefail

SECURE=0
if [ "${1:-}" = "--secure" ]; then
  SECURE=1
  shift
fi
BUILD=${1:-build}
BUILD=$(cd "$BUILD" 2>/dev/null && pwd) || { echo "demo: build directory '${1:-build}' not found (make build)" >&2; exit 1; }
BIN=$BUILD/bin
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$ROOT"  # the launch file and the protocol use paths relative to the repository root

DOMAIN=${CEAC_DEMO_DOMAIN:-90}
OUT=runs/demo                     # fixed: deploy/sim_study.yaml records into runs/demo/sessions/
PARTICIPANT=demo01
PROTOCOL=deploy/protocols/demo.yaml
SESSION_DIR=$OUT/sessions/$PARTICIPANT-demo  # <participant>-<protocol name> (docs/protocol.md)
LOGS=$OUT/logs
REPORT=$OUT/report
WHATIF=$OUT/whatif

T0=$SECONDS
step=0
banner() {
  step=$((step + 1))
  printf '\n== [%d/8 %s] %s ==\n' "$step" "$(elapsed)" "$*"
}
elapsed() { local s=$((SECONDS - T0)); printf '%02d:%02d' $((s / 60)) $((s % 60)); }

LAUNCH_PID=""
fail() {
  echo "" >&2
  echo "demo: FAILED: $*" >&2
  if [ -f "$LOGS/launch.log" ]; then
    echo "---- last lines of $LOGS/launch.log (the services) ----" >&2
    tail -n 40 "$LOGS/launch.log" >&2
  fi
  if [ -n "${FAIL_LOG:-}" ] && [ -f "$FAIL_LOG" ]; then
    echo "---- last lines of $FAIL_LOG ----" >&2
    tail -n 40 "$FAIL_LOG" >&2
  fi
  echo "demo: logs in $LOGS/" >&2
  exit 1
}

# Stops the services: SIGTERM to ceac launch (it stops its processes in reverse order, SIGKILL
# after the launch file's stop_timeout_s), then SIGKILL of its whole process group as a last resort.
stop_services() {
  [ -n "$LAUNCH_PID" ] || return 0
  local pid=$LAUNCH_PID status=0
  LAUNCH_PID=""
  if kill -0 "$pid" 2>/dev/null; then
    kill -TERM "$pid" 2>/dev/null || true
    for _ in $(seq 1 150); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
    if kill -0 "$pid" 2>/dev/null; then
      echo "demo: ceac launch did not stop in 15 s: killing its process group" >&2
      kill -KILL -- "-$pid" 2>/dev/null || true
    fi
  fi
  wait "$pid" 2>/dev/null || status=$?
  return $status
}
on_exit() {
  local rc=$?
  stop_services || true
  exit $rc
}
trap on_exit EXIT
trap 'echo "demo: interrupted" >&2; exit 130' INT TERM

for exe in ceac ceac-logger ceac-tracker ceac-controller ceac-task ceac-sim ceac-clock; do
  [ -x "$BIN/$exe" ] || { echo "demo: $BIN/$exe is missing: build all targets first (make build)" >&2; exit 1; }
done
# A fresh demo directory every run (the session would otherwise resume, "all done").
rm -rf "$OUT"
mkdir -p "$LOGS"
echo "ceac demo: a simulated session end to end (DDS domain $DOMAIN, outputs in $OUT/)"
if [ "$SECURE" -eq 1 ]; then
  "$BIN/ceac" security init "$OUT/security" --days 1 >"$LOGS/security.log" 2>&1 \
    || { cat "$LOGS/security.log" >&2; echo "demo: ceac security init failed" >&2; exit 1; }
  # Inherited by ceac launch (every service) and ceac session: each takes its role's identity.
  export CEAC_SECURITY_DIR=$ROOT/$OUT/security
  echo "DDS-Security on: lab certificates in $OUT/security/ (docs/security.md)"
fi

banner "replaying the bundled trunk recording through CEAC and CCC"
for law in ceac ccc; do
  FAIL_LOG=$LOGS/replay_$law.log
  "$BIN/ceac" replay --controller "$law" --input deploy/data/trunk_demo.csv \
    --output "$OUT/replay_$law.csv" --summary >"$FAIL_LOG" 2>&1 || fail "ceac replay --controller $law"
  sed 's/^/  /' "$FAIL_LOG"
done
echo "replay outputs: $OUT/replay_{ceac,ccc}.csv (t, phi, phi_ref, error, omega, theta per sample)"

FAIL_LOG=""
banner "starting the simulated study: ceac launch deploy/sim_study.yaml --domain $DOMAIN"
# Own process group (setsid), so that a last-resort SIGKILL reaches every service.
setsid "$BIN/ceac" launch deploy/sim_study.yaml --domain "$DOMAIN" >"$LOGS/launch.log" 2>&1 &
LAUNCH_PID=$!
echo "services: logger, tracker (UDP 127.0.0.1:5005), controller --sim, task --headless, sim;"
echo "their logs: $LOGS/launch.log"
# The logger must be recording before the session starts (task states are not re-sent later).
for _ in $(seq 1 300); do
  grep -q "recording .* topics into" "$LOGS/launch.log" 2>/dev/null && break
  kill -0 "$LAUNCH_PID" 2>/dev/null || fail "ceac launch exited while starting"
  sleep 0.1
done
grep -q "recording .* topics into" "$LOGS/launch.log" || fail "the logger did not start in 30 s"
echo "logger recording into $SESSION_DIR/recording.db"

banner "running the session: ceac session --protocol $PROTOCOL --participant $PARTICIPANT --sim --require-logger"
echo "(2 small-path FAST drawing trials and 1 reaching round per arm; the simulated participant"
echo " performs them in real time - about 2 minutes; progress below)"
FAIL_LOG=$LOGS/session.log
session_rc=0
"$BIN/ceac" session --protocol "$PROTOCOL" --participant "$PARTICIPANT" --stature 1.80 --sim \
  --require-logger --sessions "$OUT/sessions" --domain "$DOMAIN" 2>&1 | tee "$FAIL_LOG" || session_rc=$?
[ "$session_rc" -eq 0 ] || fail "ceac session exited with $session_rc (2: trials left unfinished)"
kill -0 "$LAUNCH_PID" 2>/dev/null || fail "a service stopped during the session"

banner "stopping the services"
sleep 0.5  # the last trial_end / session_end reach the logger's next commit (every 50 ms)
FAIL_LOG=""
stop_services || fail "ceac launch exited with an error (a service failed)"
grep "ceac-logger.*stopped:" "$LOGS/launch.log" | sed 's/^/  /' || true

banner "exporting the recording: ceac export $SESSION_DIR"
FAIL_LOG=$LOGS/export.log
"$BIN/ceac" export "$SESSION_DIR" >"$FAIL_LOG" 2>&1 || fail "ceac export"
sed 's/^/  /' "$FAIL_LOG" | tail -n 20
[ -s "$SESSION_DIR/trials.csv" ] || fail "ceac export wrote no trials.csv"

# The figures as a paper takes them (SVG, PDF at a journal column's size) beside the PNGs; the
# PNGs at 150 dpi (the default 300 would double the report's time for a screen's look).
banner "analysing: ceac report --format png,svg,pdf --dpi 150 --out $REPORT $SESSION_DIR"
FAIL_LOG=$LOGS/report.log
report_rc=0
report_t0=$SECONDS
"$BIN/ceac" report --format png,svg,pdf --dpi 150 --out "$REPORT" "$SESSION_DIR" >"$FAIL_LOG" 2>&1 \
  || report_rc=$?
case $report_rc in
  0) ;;
  3) echo "demo: note: some trials could not be analysed (listed in the report)" ;;
  *) fail "ceac report exited with $report_rc" ;;
esac
[ -s "$REPORT/index.html" ] || fail "ceac report wrote no index.html"
echo "report written in $((SECONDS - report_t0)) s"

# Open loop on the recorded trunk (docs/simulation.md, "What-if on recordings"): the recorded law
# must give back the recorded elbow; another law shows what it would have done with that motion.
banner "what-if on the recording: ceac whatif $SESSION_DIR --controller ceac|ccc"
for law in ceac ccc; do
  FAIL_LOG=$LOGS/whatif_$law.log
  "$BIN/ceac" whatif "$SESSION_DIR" --controller "$law" --output "$WHATIF/$law" >"$FAIL_LOG" 2>&1 \
    || fail "ceac whatif --controller $law"
  echo "  --controller $law (elbow ROM / total recorded vs what-if, RMS difference in deg):"
  grep -E '^(trial|natural|prosthesis)' "$FAIL_LOG" | sed 's/^/    /'
done

banner "done in $(elapsed)"
echo "trials (from $SESSION_DIR/trials.csv):"
awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) c[$i] = i; next }
         { printf "  %-34s %7.2f s  %5d frames\n", $c["trial_id"], $c["completion_time_s"], $c["samples"] }' \
  "$SESSION_DIR/trials.csv"
echo ""
echo "session:   $SESSION_DIR/ (session.json, progress.json, recording.db, trials.csv, trials/)"
echo "report:    $ROOT/$REPORT/index.html"
count() { find "$REPORT/figures" -maxdepth 1 -name "*.$1" 2>/dev/null | wc -l; }
echo "figures:   $ROOT/$REPORT/figures/ ($(count png) PNG, $(count svg) SVG, $(count pdf) PDF;" \
  "the paper's composites: fig*_*)"
echo "metrics:   $REPORT/metrics.csv, $REPORT/stats.json"
echo "what-if:   $ROOT/$WHATIF/{ceac,ccc}/ (whatif.csv, trials/, figures/)"
echo "task view: $OUT/task/ (headless video and snapshots per trial)"
echo "logs:      $LOGS/"
