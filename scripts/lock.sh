#!/usr/bin/env bash
# Rewrites the Python locks: python/locks/NAME.txt, the exact and hashed set of every package an
# environment of scripts/test.sh or scripts/bench.sh installs, from python/locks/NAME.in (ranges).
#   bash scripts/lock.sh            re-resolve, keeping every pin that still satisfies the .in
#   bash scripts/lock.sh --upgrade  take the newest release the ranges allow (the upgrade command)
#   bash scripts/lock.sh NAME...    only those locks
# Needs the package index; the locks it writes are what a fresh machine installs, so commit them
# and run `bash scripts/test.sh` (it rebuilds every environment whose lock changed).
set -euo pipefail
cd "$(dirname "$0")/.."
upgrade=()
names=()
for a in "$@"; do
  case "$a" in
    --upgrade) upgrade=(--upgrade) ;;
    -*) echo "lock.sh: unknown option $a (expected --upgrade or lock names)" >&2; exit 2 ;;
    *) names+=("$a") ;;
  esac
done
[ ${#names[@]} -gt 0 ] || names=(tools test gym12 bench lowest highest franka)

# uv, at the version tools.in pins, in .venv-tools (bootstrapped without hashes the first time).
if [ ! -x .venv-tools/bin/uv ]; then
  python3 -m venv .venv-tools
  if [ -f python/locks/tools.txt ]; then
    .venv-tools/bin/python -m pip install --quiet --require-hashes -r python/locks/tools.txt
  else
    .venv-tools/bin/python -m pip install --quiet -r python/locks/tools.in
  fi
fi
uv=.venv-tools/bin/uv
py=$(command -v python3)

compile() {  # compile NAME [extra uv args...]
  local name=$1
  shift
  [ -f "python/locks/$name.in" ] || { echo "lock.sh: python/locks/$name.in is missing" >&2; exit 2; }
  echo "== python/locks/$name.txt"
  "$uv" pip compile "python/locks/$name.in" --output-file "python/locks/$name.txt" \
    --python "$py" --generate-hashes --quiet --custom-compile-command "bash scripts/lock.sh" \
    "${upgrade[@]}" "$@"
}

for name in "${names[@]}"; do
  case "$name" in
    gym12)
      # torch at test.txt's version, so that .venv-gym12 takes it from the same cached wheel.
      c=$(mktemp)
      grep -E '^torch==' python/locks/test.txt | sed 's/ .*//' >"$c"
      compile gym12 --constraint "$c"
      rm -f "$c"
      ;;
    lowest) compile lowest --resolution lowest-direct ;;
    franka) [ -f python/locks/franka.in ] && compile franka || echo "(no python/locks/franka.in yet)" ;;
    *) compile "$name" ;;
  esac
done
