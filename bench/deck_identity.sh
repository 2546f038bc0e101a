#!/usr/bin/env bash
# Render every deck of every shipped workflow at BASE (a commit, default HEAD) and at the
# work tree, and compare them byte for byte: a refactor must not change what the engine runs.
#   bash bench/deck_identity.sh [BASE]
# Prints one line per workflow and exits non-zero when any deck or rig file differs.
set -euo pipefail
cd "$(dirname "$0")/.."
base=${1:-HEAD}
python=${PYTHON:-.venv/bin/python}
python="$(cd "$(dirname "$python")" && pwd)/$(basename "$python")"  # absolute, links kept
tmp=$(mktemp -d)
trap 'git worktree remove --force "$tmp/base" >/dev/null 2>&1 || true; rm -rf "$tmp"' EXIT
git worktree add --detach -q "$tmp/base" "$base"

render_all() {  # render_all TREE OUT
  local tree=$1 out=$2 wf name
  for wf in workflows/*.yaml; do
    name=$(basename "$wf" .yaml)
    (cd "$tree" && PYTHONPATH="$tree" DEMCAL_TEMPLATES="$tree/templates" \
      "$python" -m orchestrator render "$wf" --out "$out/$name" >/dev/null 2>&1) \
      || { mkdir -p "$out"; echo "render failed" > "$out/$name.failed"; }
  done
}
render_all "$tmp/base" "$tmp/before"
render_all "$PWD" "$tmp/after"

status=0
for wf in workflows/*.yaml; do
  name=$(basename "$wf" .yaml)
  files=$(cd "$tmp/after" && find "$name" -type f 2>/dev/null | wc -l)
  if diff -r "$tmp/before/$name" "$tmp/after/$name" >/dev/null 2>&1 \
    && [ ! -e "$tmp/before/$name.failed" ] && [ ! -e "$tmp/after/$name.failed" ]; then
    echo "identical  $name ($files files)"
  else
    echo "DIFFERENT  $name"
    diff -r "$tmp/before/$name" "$tmp/after/$name" | head -20 || true
    status=1
  fi
done
exit "$status"
