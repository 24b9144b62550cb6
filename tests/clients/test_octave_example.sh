#!/usr/bin/env bash
# clients/octave/run_experiment.m against a live `flexlab serve`: it runs
# fig3_2_lqr_step and must print the step figures docs/experiments.md tabulates.
# Exit 77 (CTest SKIP_RETURN_CODE) when octave is not installed.
# Environment: FLEXLAB_BIN, FLEXLAB_WEB, FLEXLAB_CONFIG (default the source tree's config/).
set -euo pipefail

if ! command -v octave >/dev/null 2>&1; then
  echo "test_octave_example: octave is not installed: skipped"
  exit 77
fi
for tool in curl python3; do
  command -v "$tool" >/dev/null 2>&1 || { echo "test_octave_example: $tool is needed" >&2; exit 1; }
done
: "${FLEXLAB_BIN:?set FLEXLAB_BIN}" "${FLEXLAB_WEB:?set FLEXLAB_WEB}"
src=$(cd "$(dirname "$0")/../.." && pwd)
config=${FLEXLAB_CONFIG:-$src/config}

dir=$(mktemp -d)
pid=""
cleanup() {
  if [[ -n $pid ]] && kill -0 "$pid" 2>/dev/null; then
    kill "$pid"
    wait "$pid" 2>/dev/null || true
  fi
  rm -rf "$dir"
}
trap cleanup EXIT

port=""
for ((try = 0; try < 3; try++)); do
  port=$(python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
  (cd "$dir" && exec "$FLEXLAB_BIN" serve --host 127.0.0.1 --port "$port" --web "$FLEXLAB_WEB" \
      --results "$dir/results" --config-dir "$config") >"$dir/serve.log" 2>&1 &
  pid=$!
  for _ in $(seq 150); do
    if curl -sf "http://127.0.0.1:$port/api/health" >/dev/null 2>&1; then break 2; fi
    kill -0 "$pid" 2>/dev/null || break
    sleep 0.1
  done
  kill "$pid" 2>/dev/null || true
  wait "$pid" 2>/dev/null || true
  pid=""
done
if [[ -z $pid ]]; then
  echo "test_octave_example: flexlab serve did not start:" >&2
  cat "$dir/serve.log" >&2
  exit 1
fi

out="$dir/octave.out"
if ! octave --no-gui --no-window-system --quiet --norc --eval \
    "addpath('$src/clients/octave'); st = run_experiment('http://127.0.0.1:$port', 'fig3_2_lqr_step', ''); if ~strcmp(st.state, 'done'), exit(1); end" \
    >"$out" 2>&1; then
  echo "test_octave_example: run_experiment failed:" >&2
  cat "$out" >&2
  exit 1
fi
cat "$out"

fail=0
expect() {
  if ! grep -qF -- "$1" "$out"; then
    echo "test_octave_example: missing from the output: $1" >&2
    fail=1
  fi
}
# docs/experiments.md, fig3_2_lqr_step on the nonlinear plant; 1 s at 1 kHz = 1000 rows.
expect "step of 4.00 deg on nonlinear: rise 0.098 s, settling 0.271 s, overshoot 4.6 %"
expect "torque -3.45 ... 18.63 N.m"
expect "run nonlinear: 1000 periods of 0.001 s, ok=1"
expect "nonlinear: 1000 rows x 106 columns; q at t = 0.999 s: 94.000 deg"
exit $fail
