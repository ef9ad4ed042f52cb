#!/bin/sh
# Runs a command (xvfb-run ... pvpython ...) up to three times while it fails to
# connect to its fresh X server: under load, pvpython sometimes aborts with
# "bad X server connection" although xvfb-run started Xvfb. Any other failure
# counts at once. Prints every attempt's output, so ctest's patterns see it.
attempt=1
while :; do
  out=$("$@" 2>&1)
  code=$?
  printf '%s\n' "$out"
  case "$out" in
    *"bad X server connection"*) ;;
    *) exit $code ;;
  esac
  [ $attempt -ge 3 ] && exit 1
  echo "xvfb_retry: X connection failed, attempt $attempt of 3; retrying"
  attempt=$((attempt + 1))
  sleep 2
done
