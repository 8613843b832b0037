#!/usr/bin/env bash
# Seeds the fuzz corpora (fuzz/corpus/, not committed) with every model in the
# repository: as plain text for front_end, and behind the text-mode byte 0x00 for
# kernel_text (its odd first bytes select random models built from the rest).
set -euo pipefail
cd "$(dirname "$0")"
mkdir -p corpus/front_end corpus/kernel_text
find .. -name '*.eom' -not -path '*/target/*' -print0 | while IFS= read -r -d '' f; do
    name=$(echo "$f" | sed 's|[./]|_|g')
    cp "$f" "corpus/front_end/$name"
    { printf '\0'; cat "$f"; } > "corpus/kernel_text/$name"
done
echo "seeded $(ls corpus/front_end | wc -l) models"
