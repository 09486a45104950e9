#!/usr/bin/env bash
# The farm tests' venv: openjd-cli and opencue-pyoutline from PyPI (requirements.txt), made
# once per build tree and reused while requirements.txt and the Python stay the same.
#   make_venv.sh VENV_DIR PYTHON REQUIREMENTS
# Exit 0: the venv is ready. Exit 77 (ctest's skip): PyPI cannot be reached; VENV_DIR.unreachable
# then says why, and the farm tests skip with that message. Exit 1: anything else (no venv
# module, a pinned version missing from PyPI, ...), which fails the tests that need the venv.
# A lock (flock) serialises concurrent callers, e.g. two ctest runs on one build tree.
set -u
venv=$1 python=$2 req=$3
say() { echo "farm venv: $*" >&2; }
mkdir -p "$(dirname "$venv")"
exec 9>"$venv.lock"
flock 9

want="$(sha256sum <"$req" | cut -d' ' -f1) $("$python" -c 'import sys; print(sys.version.split()[0])')"
if [ -f "$venv/.ssdo-farm-ready" ] && [ "$(cat "$venv/.ssdo-farm-ready")" = "$want" ]; then
  say "$venv is ready (requirements unchanged)"
  exit 0
fi
# Made in place (a venv's scripts name its path); the stamp, written last, marks it ready.
rm -rf "$venv" "$venv.unreachable"
"$python" -m venv "$venv" || { say "'$python -m venv' failed (Debian: apt-get install python3-venv)"; exit 1; }
log=$venv.pip.log
say "installing $(grep -cv '^\s*\(#\|$\)' "$req") pinned packages from PyPI into $venv"
if ! "$venv/bin/pip" install --disable-pip-version-check --no-input --retries 2 --timeout 30 \
       -r "$req" >"$log" 2>&1; then
  # pip says 'from versions: none' for a name it could not look up at all; the network
  # errors below are what it logs when the index itself cannot be reached.
  if grep -qE 'NewConnectionError|ConnectTimeoutError|ReadTimeoutError|Temporary failure in name resolution|Name or service not known|Network is unreachable|ProxyError|SSLError|Connection refused' "$log"; then
    why=$(grep -m1 -oE "\[Errno -?[0-9]+\] [^')\"]*|Temporary failure in name resolution|timed out|ProxyError|SSLError" "$log")
    echo "PyPI unreachable (${why:-network error} at ${PIP_INDEX_URL:-https://pypi.org/simple}); pip's log: $log" >"$venv.unreachable"
    rm -rf "$venv"
    say "SKIP: $(cat "$venv.unreachable")"
    exit 77
  fi
  say "pip install failed; its log ($log):"
  tail -n 30 "$log" >&2
  rm -rf "$venv"
  exit 1
fi
echo "$want" >"$venv/.ssdo-farm-ready"
say "$venv is ready: $("$venv/bin/openjd" --version 2>&1 | tr '\n' ' ')"
