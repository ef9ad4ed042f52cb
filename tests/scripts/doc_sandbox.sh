# Sourced by run_tutorial.sh and check_troubleshooting.sh: their shared start.
# doc_sandbox REPO BIN_DIR WORK [SUBDIR...]: checks the arguments, sets repo, bin and work
# (absolute), and fills WORK/root with links to the repository's top-level entries (not
# out/ or build*), so the documented commands run from a repository root and write there.
doc_sandbox() {
  repo=$(cd "$1" && pwd) || exit 2
  bin=$(cd "$2" && pwd) || exit 2
  work=$3
  shift 3
  [ -n "$work" ] || exit 2
  rm -rf "$work"
  mkdir -p "$work/root" || exit 2
  for sub in "$@"; do mkdir -p "$work/$sub" || exit 2; done
  work=$(cd "$work" && pwd)
  local entry name
  for entry in "$repo"/*; do
    name=${entry##*/}
    case $name in out | build*) continue ;; esac
    ln -s "$entry" "$work/root/$name"
  done
}
