#!/usr/bin/env bash
# Runs the commands of docs/tutorial.md, so the tutorial cannot drift from what firn does.
#
#   run_tutorial.sh REPO BIN_DIR WORK
#
# REPO is the source tree, BIN_DIR the folder of the firn under test, and WORK a scratch
# folder (emptied first). Every fenced block whose info string starts with "sh tested"
# (```sh tested) runs, in the order of the document, as a script of its own under
# `bash -e -o pipefail`, with BIN_DIR first on PATH (the tutorial says `firn ...`).
# Blocks with a plain ```sh (apt, the ParaView GUI, PATH set-up) are not run.
#
# Nothing is written into the repository: the blocks run in WORK/root, a stand-in for the
# repository root that holds a symbolic link to each top-level entry of REPO except out/
# and build*/. The tutorial writes only under out/, which so is WORK/root/out.
#
# A block tagged pvpython as well (```sh tested pvpython) needs pvpython and xvfb-run: it
# is SKIPPED when either is missing, and retried (5 tries, 2-8 s apart) when pvpython aborts with
# "bad X server connection" (a race of a fresh Xvfb under load, as in xvfb_retry.sh).
# A block ```lua file=PATH must equal the file PATH: the tutorial shows its scene in full.
# Fences must start in the first column. Fails naming the first block that failed.
set -u
if [ $# -ne 3 ]; then
  echo "usage: run_tutorial.sh REPO BIN_DIR WORK" >&2
  exit 2
fi
. "$(dirname "$0")/doc_sandbox.sh"
doc_sandbox "$1" "$2" "$3" blocks
doc="$repo/docs/tutorial.md"
fence='```'

# Split the document: blocks/N.sh (a tested block), blocks/N.info ("LINE TAGS..."),
# blocks/N.lua + N.file (a shown file). Then run them in order.
kind="" n=0 lineno=0 bad=0
while IFS= read -r line || [ -n "$line" ]; do
  lineno=$((lineno + 1))
  if [ -z "$kind" ]; then
    case $line in
      "$fence"*)
        read -r -a words <<<"${line#"$fence"}"
        if [ "${words[0]:-}" = sh ] && [ "${words[1]:-}" = tested ]; then
          n=$((n + 1)) kind=sh
          echo "$lineno ${words[*]:2}" >"$work/blocks/$n.info"
          : >"$work/blocks/$n.sh"
        elif [ "${words[0]:-}" = lua ] && [[ ${words[1]:-} == file=* ]]; then
          n=$((n + 1)) kind=lua
          echo "$lineno ${words[1]#file=}" >"$work/blocks/$n.file"
          : >"$work/blocks/$n.lua"
        else
          kind=other
        fi
        ;;
    esac
    if [[ $line =~ ^[[:space:]]+"$fence"sh\ tested ]]; then
      echo "FAILED: docs/tutorial.md line $lineno: an indented \`\`\`sh tested fence is not run; unindent it"
      bad=1
    fi
  elif [ "$line" = "$fence" ]; then
    kind=""
  elif [ "$kind" = sh ]; then
    printf '%s\n' "$line" >>"$work/blocks/$n.sh"
  elif [ "$kind" = lua ]; then
    printf '%s\n' "$line" >>"$work/blocks/$n.lua"
  fi
done <"$doc"
if [ -n "$kind" ]; then
  echo "FAILED: docs/tutorial.md: a fenced block is not closed"
  exit 1
fi
[ $bad -eq 0 ] || exit 1

tested=0 skipped=0
for ((i = 1; i <= n; i++)); do
  if [ -f "$work/blocks/$i.file" ]; then
    read -r at path <"$work/blocks/$i.file"
    if ! cmp -s "$work/blocks/$i.lua" "$repo/$path"; then
      echo "FAILED: docs/tutorial.md line $at: the listing of $path differs from the file:"
      diff -u "$repo/$path" "$work/blocks/$i.lua"
      exit 1
    fi
    echo "== docs/tutorial.md line $at: the listing of $path equals the file"
    continue
  fi
  read -r at tags <"$work/blocks/$i.info"
  first=$(grep -m1 -v '^[[:space:]]*$' "$work/blocks/$i.sh")
  echo "== docs/tutorial.md line $at: $first"
  tries=1
  case " $tags " in
    *" pvpython "*)
      if ! command -v pvpython >/dev/null || ! command -v xvfb-run >/dev/null; then
        echo "SKIPPED (no pvpython or xvfb-run): $first"
        skipped=$((skipped + 1))
        continue
      fi
      tries=5
      ;;
  esac
  for ((try = 1; ; try++)); do
    out=$(cd "$work/root" && PATH="$bin:$PATH" bash -e -o pipefail "$work/blocks/$i.sh" 2>&1)
    rc=$?
    printf '%s\n' "$out"
    [ $rc -ne 0 ] && [ $try -lt $tries ] && [[ $out == *"bad X server connection"* ]] || break
    echo "(X connection failed, try $try of $tries; again)"
    sleep $((2 * try))
  done
  if [ $rc -ne 0 ]; then
    echo "FAILED: the tutorial block at docs/tutorial.md line $at exited with $rc: $first"
    exit 1
  fi
  tested=$((tested + 1))
done
if [ $tested -eq 0 ]; then
  echo "FAILED: no \`\`\`sh tested block ran from $doc"
  exit 1
fi
echo "tutorial: $tested tested blocks passed, $skipped skipped (output in $work/root/out)"
