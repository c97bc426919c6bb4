#!/usr/bin/env bash
# Fails when README.md, docs/ or the sources speak of the project's history instead of the
# software as it is: development sessions or rounds, issue numbers, dates, clock times, commit
# hashes, "at first" / "before this", links into a folder outside the repository. The story
# of the project is in `git log`; what was tried and not kept is in docs/method.md's
# "alternatives considered" tables.
set -euo pipefail
cd "$(dirname "$0")/.."
# One Perl regex per kind (case-insensitive).
patterns=(
  '\bsessions?\b'
  '\b(development )?rounds? of (development|work)\b'
  '\bissues? #?[0-9]+\b'
  '\b20[0-9]{2}-[01][0-9]-[0-3][0-9]\b'
  '\b[0-2]?[0-9]:[0-5][0-9](:[0-5][0-9])? ?(utc|h)\b'
  '\b[0-2][0-9]:[0-5][0-9][–-][0-2][0-9]:[0-5][0-9]\b'
  '\bcommit [0-9a-f]{7,40}\b'
  '\b(?=[0-9a-f]*[0-9])(?=[0-9a-f]*[a-f])[0-9a-f]{7,40}\b'
  '\b(at first|before this|the commit before|not rerun since|since the fix)\b'
  '\.\./shared'
)
# Legitimate uses: the browser's session storage.
allow='session ?storage|sessionStorage'
files=(README.md docs/*.md)
status=0
for p in "${patterns[@]}"; do
  hits=$(grep -HnPi "$p" "${files[@]}" | grep -vPi "$allow" || true)
  if [ -n "$hits" ]; then
    echo "history words ($p):"
    echo "$hits" | head -20
    status=1
  fi
done
if [ $status -ne 0 ]; then
  echo "check-words: README.md and docs/ should say what the software is, in the present tense"
fi
exit $status
