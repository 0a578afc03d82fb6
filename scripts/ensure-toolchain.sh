#!/usr/bin/env bash
# rust-toolchain.toml pins the toolchain by its number, 1.95.0, which no machine here can
# download. Where rustup knows this machine's one toolchain only as `stable` and that is
# 1.95.0, name it 1.95.0 too (rustup refuses `toolchain link` for such a name, so a symlink),
# so that cargo works with the pin instead of failing with "toolchain not installed".
# Another stable stays as it is: then the pin fails loudly, as it should.
set -euo pipefail
cd "$(dirname "$0")/.."
channel="$(sed -n 's/^channel *= *"\(.*\)"/\1/p' rust-toolchain.toml)"
if rustup toolchain list | grep -q "^$channel-"; then
  exit 0
fi
if rustup run stable rustc -V | grep -q "^rustc $channel "; then
  host="$(rustup run stable rustc -vV | sed -n 's/^host: //p')"
  toolchains="${RUSTUP_HOME:-$HOME/.rustup}/toolchains"
  ln -s "$(rustup run stable rustc --print sysroot)" "$toolchains/$channel-$host"
  echo "ensure-toolchain: $channel-$host -> stable ($(rustup run stable rustc -V))"
else
  echo "ensure-toolchain: toolchain $channel is not installed and stable is $(rustup run stable rustc -V)" >&2
  exit 1
fi
