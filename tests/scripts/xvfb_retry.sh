#!/bin/sh
# Usage: xvfb_retry.sh COMMAND ARGS... (e.g. pvpython paraview_check.py ...)
#
# Runs COMMAND with DISPLAY set to an Xvfb server of its own, up to five times while it fails
# to connect: under load pvpython sometimes aborts with "bad X server connection" although the
# server was started (three tries in a row failed with three CPU-bound jobs beside the tests on
# 2 cores), so the pause between tries grows (2, 4, 6, 8 s). Any other failure counts at once.
# Prints every attempt's output, so ctest's patterns see it.
#
# The script starts Xvfb itself (not through xvfb-run) so that it knows the server's pid and
# stops it after every attempt and on any exit: an Xvfb left behind by an aborted attempt kept
# its display and broke later tests. -displayfd makes the server pick a free display and say
# which once it accepts connections.
: "${XVFB:=Xvfb}"
dir=$(mktemp -d "${TMPDIR:-/tmp}/xvfb_retry.XXXXXX") || exit 1
xvfb_pid="" command_pid=""
stop_xvfb() {
  if [ -n "$command_pid" ]; then
    kill "$command_pid" 2>/dev/null
    command_pid=""
  fi
  if [ -n "$xvfb_pid" ]; then
    kill "$xvfb_pid" 2>/dev/null
    wait "$xvfb_pid" 2>/dev/null
    xvfb_pid=""
  fi
}
trap 'stop_xvfb; rm -rf "$dir"' EXIT
trap 'exit 143' TERM HUP
trap 'exit 130' INT

attempt=1
while :; do
  : >"$dir/display"
  "$XVFB" -displayfd 3 -screen 0 1280x1024x24 -nolisten tcp 3>"$dir/display" 2>"$dir/xvfb.log" &
  xvfb_pid=$!
  waited=0
  while [ ! -s "$dir/display" ] && [ $waited -lt 200 ] && kill -0 "$xvfb_pid" 2>/dev/null; do
    sleep 0.05
    waited=$((waited + 1))
  done
  display=$(tr -d '\n' <"$dir/display")
  if [ -z "$display" ]; then
    out="xvfb_retry: $XVFB did not start within 10 s: $(tail -n 3 "$dir/xvfb.log")
bad X server connection (no display)"
    code=1
  else
    # In the background and waited for, so that a TERM or INT stops it and the server at once.
    DISPLAY=":$display" "$@" >"$dir/out" 2>&1 &
    command_pid=$!
    wait "$command_pid"
    code=$?
    command_pid=""
    out=$(cat "$dir/out")
  fi
  stop_xvfb
  printf '%s\n' "$out"
  case "$out" in
    *"bad X server connection"*) ;;
    *) exit $code ;;
  esac
  [ $attempt -ge 5 ] && exit 1
  echo "xvfb_retry: X connection failed, attempt $attempt of 5; retrying"
  sleep $((2 * attempt))
  attempt=$((attempt + 1))
done
