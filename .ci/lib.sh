# Shared by the scripts in .ci/checks/ (sourced, not run: .ci/run runs every checks/*.sh).
# Set CHECK to the script's name before sourcing; messages are prefixed with it.

# Run a command as root: directly when we are root, else through sudo without a password.
as_root() {
  if [ "$(id -u)" = 0 ]; then
    "$@"
  elif command -v sudo >/dev/null 2>&1; then
    sudo -n "$@"
  else
    echo "${CHECK:-ci}: need root to run: $*" >&2
    return 1
  fi
}

# Install Debian packages, refreshing the package lists once per script.
apt_updated=
apt_install() {
  if [ -z "$apt_updated" ]; then
    as_root apt-get update -q
    apt_updated=1
  fi
  as_root apt-get install -y -q "$@"
}

# The folder cargo builds into, as cargo itself reports it: CARGO_TARGET_DIR, a config's
# build.target-dir, or the workspace's target/. Binaries are found there, never at a
# hard-coded target/.
cargo_target_dir() {
  cargo metadata --format-version 1 --no-deps |
    sed -n 's/.*"target_directory":"\([^"]*\)".*/\1/p'
}
