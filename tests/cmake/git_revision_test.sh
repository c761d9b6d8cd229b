#!/bin/bash
# cmake/GitRevision.cmake, the build-time git revision: a clean checkout gives HEAD's 12-digit hash,
# a changed tracked file appends -dirty, an untracked file does not, a new commit gives the new hash,
# an unchanged revision leaves the header untouched, and a folder outside git gives "unknown".
# Usage: git_revision_test.sh <cmake> <GitRevision.cmake>; exit 77 (skipped) without git.
set -euo pipefail
CMAKE=$1
SCRIPT=$2
command -v git > /dev/null || { echo "git not found: skipped"; exit 77; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
rev() { "$CMAKE" -DSRC="$1" -DOUT="$tmp/h.h" -P "$SCRIPT" && sed -n 's/^#define IR2L_GIT_REVISION "\(.*\)"$/\1/p' "$tmp/h.h"; }

mkdir "$tmp/outside"
[ "$(GIT_CEILING_DIRECTORIES=$tmp rev "$tmp/outside")" = unknown ] || fail "outside git: expected unknown"

repo=$tmp/repo
git init -q "$repo"
git -C "$repo" -c user.name=t -c user.email=t@t commit -q --allow-empty -m one
echo a > "$repo/f.txt"
git -C "$repo" add f.txt
git -C "$repo" -c user.name=t -c user.email=t@t commit -q -m two
head1=$(git -C "$repo" rev-parse --short=12 HEAD)
[ "$(rev "$repo")" = "$head1" ] || fail "clean: expected $head1, got $(rev "$repo")"

touch -d '2001-01-01' "$tmp/h.h"
rev "$repo" > /dev/null
[ "$(stat -c %Y "$tmp/h.h")" = "$(date -d '2001-01-01' +%s)" ] || fail "unchanged revision rewrote the header"

echo untracked > "$repo/new.txt"
[ "$(rev "$repo")" = "$head1" ] || fail "an untracked file made it dirty"
echo b > "$repo/f.txt"
[ "$(rev "$repo")" = "$head1-dirty" ] || fail "changed tracked file: expected $head1-dirty"
touch "$repo/f.txt"
git -C "$repo" checkout -q f.txt
touch "$repo/f.txt"  # same content, new mtime: not dirty
[ "$(rev "$repo")" = "$head1" ] || fail "touched but unchanged file counted as dirty"

git -C "$repo" -c user.name=t -c user.email=t@t commit -q --allow-empty -m three
head2=$(git -C "$repo" rev-parse --short=12 HEAD)
[ "$(rev "$repo")" = "$head2" ] || fail "new commit: expected $head2"
echo "git revision script: ok ($head1, $head1-dirty, $head2, unknown)"
