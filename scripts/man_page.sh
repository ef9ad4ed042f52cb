#!/usr/bin/env bash
# Writes firn's man page, FIRN.1, from its --help with help2man, and a section for each subcommand
# (the subcommands as `firn --help` lists them, each with its own --help).
#
#   man_page.sh HELP2MAN FIRN OUT
set -euo pipefail
help2man=$1 firn=$2 out=$3
include=$(mktemp)
trap 'rm -f "$include"' EXIT
commands=$("$firn" --help | awk '/^Subcommands:/ { on = 1; next } on && /^  [a-z]/ { print $1 } on && /^$/ { on = 0 }')
[ -n "$commands" ] || { echo "man_page.sh: $firn --help lists no subcommands" >&2; exit 1; }
{
  echo "[COMMANDS]"
  for c in $commands; do
    echo ".SS $c"
    echo ".nf"
    # (roff: a backslash doubled, a line starting with a dot escaped)
    "$firn" "$c" --help | sed -e 's/\\/\\\\/g' -e 's/^\./\\\&./'
    echo ".fi"
  done
  echo "[SEE ALSO]"
  echo "The documentation beside the program (README.md and docs/, installed in share/doc/firn):"
  echo "docs/tutorial.md, docs/scenes.md (the scene reference, also \\fBfirn doc\\fR), docs/output.md"
  echo "(what a run writes), docs/checkpoints.md, docs/cluster.md (MPI), docs/troubleshooting.md."
} >"$include"
"$help2man" --no-info --section=1 --name="discrete element simulation of snow and tools" \
  --include="$include" --output="$out.tmp" "$firn"
mv "$out.tmp" "$out"
