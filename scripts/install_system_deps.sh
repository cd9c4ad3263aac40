#!/usr/bin/env bash
# Installs what the tests need outside pip, when it is missing: Graphviz's `dot` (diagram
# rendering, Debian package graphviz) and Chromium at /usr/bin/chromium (the headless-browser
# tests drive it through Playwright, so no `playwright install`; Debian package chromium).
# Does nothing when both are there. Installs with apt-get (as root, or through sudo); on a
# machine without apt-get it names what to install and fails.
# Usage (the README's test line runs it first):  bash scripts/install_system_deps.sh
set -eu
missing=""
command -v dot >/dev/null 2>&1 || missing="$missing graphviz"
[ -x /usr/bin/chromium ] || missing="$missing chromium"
[ -z "$missing" ] && exit 0
if ! command -v apt-get >/dev/null 2>&1; then
  echo "install_system_deps: no apt-get here; install these with your package manager:$missing" >&2
  exit 1
fi
sudo=""
if [ "$(id -u)" -ne 0 ]; then
  sudo="sudo"
fi
echo "install_system_deps: apt-get install$missing" >&2
$sudo apt-get update -qq
# shellcheck disable=SC2086  # $missing is a list of package names
$sudo env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq $missing >/dev/null
