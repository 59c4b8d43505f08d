# Sourced by scripts/test.sh and scripts/bench.sh: the pinned toolchains and the locked Python
# environments. Nothing here depends on the day it runs: every package comes from a hashed lock
# (python/locks/*.txt, rewritten only by `bash scripts/lock.sh`), the Rust toolchain from
# rust-toolchain.toml.

# The Rust toolchain that rust-toolchain.toml pins (fmt and clippy lints change between releases).
# rustup would try to download a missing one; where the machine has that release under another
# name (for example `stable`), use it by that name (RUSTUP_TOOLCHAIN overrides the file for every
# cargo call after), since the release, not its name, is what the checks depend on.
ensure_rust_toolchain() {
  local want have tc
  want=$(sed -n 's/^channel *= *"\(.*\)"/\1/p' rust-toolchain.toml)
  command -v rustup >/dev/null 2>&1 || return 0   # no rustup: cargo is whatever is on PATH
  if rustup toolchain list | grep -q "^$want-"; then return 0; fi
  for tc in $(rustup toolchain list | sed 's/ .*//'); do
    have=$(RUSTUP_TOOLCHAIN=$tc rustc --version 2>/dev/null | awk '{print $2}')
    if [ "$have" = "$want" ]; then
      echo "rust: the pinned $want is installed as $tc; using it"
      export RUSTUP_TOOLCHAIN=$tc
      return 0
    fi
  done
  echo "rust: rust-toolchain.toml pins $want, which is not installed and cannot be fetched here;" >&2
  echo "      install it (rustup toolchain install $want) or edit rust-toolchain.toml" >&2
  return 1
}

# uv at the version python/locks/tools.txt pins, in .venv-tools (hash-checked install).
ensure_uv() {
  local want
  want=$(sed -n 's/^uv==\([^ ]*\).*/\1/p' python/locks/tools.txt)
  if [ ! -x .venv-tools/bin/uv ] || [ "$(.venv-tools/bin/uv --version | awk '{print $2}')" != "$want" ]; then
    rm -rf .venv-tools
    python3 -m venv .venv-tools
    .venv-tools/bin/python -m pip install --quiet --require-hashes -r python/locks/tools.txt
  fi
  UV="$(pwd)/.venv-tools/bin/uv"
  export UV
}

# locked_env NAME DIR: DIR is a venv holding exactly python/locks/NAME.txt (hash-checked). A venv
# built from another lock (its stamp differs) is removed and built anew; `uv pip sync` then
# removes whatever else was installed by hand, so the tests never run on a stale environment.
# uv installs from its wheel cache (hard links), so a rebuild downloads nothing it has seen.
locked_env() {
  local name=$1 dir=$2 lock want
  lock="python/locks/$name.txt"
  want=$(sha256sum "$lock" | cut -d' ' -f1)
  if [ ! -x "$dir/bin/python" ] || [ "$(cat "$dir/.lock-sha256" 2>/dev/null)" != "$want" ]; then
    rm -rf "$dir"
    "$UV" venv --quiet --python "$(command -v python3)" "$dir"
  fi
  "$UV" pip sync --quiet --require-hashes --python "$dir/bin/python" "$lock"
  echo "$want" >"$dir/.lock-sha256"
}
