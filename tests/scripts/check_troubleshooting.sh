#!/usr/bin/env bash
# Checks that the messages quoted in docs/troubleshooting.md are what firn prints.
#
#   check_troubleshooting.sh REPO BIN_DIR WORK
#
# Each case in the document is a ```sh block with the command, followed by a block
#
#   ```text message-of=SCENE status=N
#   what firn prints
#   ```
#
# SCENE (relative to REPO) is the scene the command runs; it must exist. The command runs
# with bash in WORK/root (symbolic links to REPO's top-level entries, so nothing is written
# into the repository), with BIN_DIR first on PATH; its exit status must be N (default 1),
# and every line of the message block must appear in its output (stdout and stderr):
# a line "..." is skipped, and "..." inside a line stands for any text (a path that differs
# from machine to machine). Every scene in tests/scenes/troubleshooting must be the SCENE
# of some case, so none is left unused. Fences must start in the first column.
set -u
if [ $# -ne 3 ]; then
  echo "usage: check_troubleshooting.sh REPO BIN_DIR WORK" >&2
  exit 2
fi
. "$(dirname "$0")/doc_sandbox.sh"
doc_sandbox "$1" "$2" "$3"
doc="$repo/docs/troubleshooting.md"
fence='```'

# match LINE PATTERN: PATTERN's pieces between "..." occur in LINE in order.
match() {
  local s=$1 pat=$2 piece
  while :; do
    piece=${pat%%...*}
    [[ $s == *"$piece"* ]] || return 1
    s=${s#*"$piece"}
    [[ $pat == *...* ]] || return 0
    pat=${pat#*...}
  done
}

failed=() cases=0 used=" "
command="" kind="" lineno=0
expected=()

check_case() {
  local scene=$1 status=$2 at=$3 out rc line o found missing=()
  cases=$((cases + 1))
  used+="$scene "
  echo "== docs/troubleshooting.md line $at: $scene"
  if [ ! -f "$repo/$scene" ]; then
    failed+=("line $at: no file $scene")
    return
  fi
  if [ -z "$command" ]; then
    failed+=("line $at: no \`\`\`sh block with the command before the message")
    return
  fi
  command=${command%$'\n'}
  printf '$ %s\n' "$command"
  out=$(cd "$work/root" && PATH="$bin:$PATH" bash -c "$command" 2>&1)
  rc=$?
  printf '%s\n' "$out"
  [ "$rc" -eq "$status" ] || missing+=("exit status $status (got $rc)")
  for line in "${expected[@]}"; do
    line=${line%$'\r'}
    [[ $line =~ ^[[:space:]]*(\.\.\.)?[[:space:]]*$ ]] && continue
    found=0
    while IFS= read -r o; do
      if match "$o" "$line"; then found=1; break; fi
    done <<<"$out"
    [ $found -eq 1 ] || missing+=("the line: $line")
  done
  if ((${#missing[@]})); then
    printf 'MISMATCH: expected %s\n' "${missing[@]}"
    failed+=("line $at ($scene): $command")
  fi
}

while IFS= read -r line || [ -n "$line" ]; do
  lineno=$((lineno + 1))
  if [ -z "$kind" ]; then
    [[ $line == "$fence"* ]] || continue
    read -r -a words <<<"${line#"$fence"}"
    case "${words[0]:-}" in
      sh) kind=sh command="" ;;
      text)
        if [[ ${words[1]:-} == message-of=* ]]; then
          kind=message scene=${words[1]#message-of=} status=1 at=$lineno expected=()
          [[ ${words[2]:-} == status=* ]] && status=${words[2]#status=}
        else
          kind=other
        fi
        ;;
      *) kind=other ;;
    esac
  elif [ "$line" = "$fence" ]; then
    if [ "$kind" = message ]; then
      check_case "$scene" "$status" "$at"
      command=""  # one command per message
    fi
    kind=""
  elif [ "$kind" = sh ]; then
    command+="$line"$'\n'
  elif [ "$kind" = message ]; then
    expected+=("$line")
  fi
done <"$doc"

for scene in "$repo"/tests/scenes/troubleshooting/*.lua; do
  [ -e "$scene" ] || continue
  rel=${scene#"$repo"/}
  [[ $used == *" $rel "* ]] || failed+=("$rel is the message-of of no case in docs/troubleshooting.md: use it or remove it")
done
if [ $cases -eq 0 ]; then
  failed+=("no \`\`\`text message-of=... block in $doc")
fi
if ((${#failed[@]})); then
  echo
  printf 'FAILED: %s\n' "${failed[@]}"
  echo "(update the message in docs/troubleshooting.md, pasting what firn prints now, or fix firn)"
  exit 1
fi
echo "troubleshooting: the messages of all $cases cases match what firn prints"
