#!/usr/bin/env bash
# Writes the checkout's commit (with -dirty for uncommitted changes to tracked files) to
# .device/commit, which travels to the card with .device; on_card.sh's builds record it in
# summary.json's provenance, where the card's copy of the tree carries stale git metadata.
#   bash bench/race/stamp_commit.sh      # before each device call
set -eu
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
[[ -d $root/.device ]] || { echo "stamp_commit.sh: no .device here (../shared/device/README.md stages it)" >&2; exit 2; }
commit=$(git -C "$root" rev-parse --short=12 HEAD)
[[ -n $(git -C "$root" status --porcelain --untracked-files=no) ]] && commit+=-dirty
echo "$commit" >"$root/.device/commit"
echo "$commit"
