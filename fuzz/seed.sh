#!/usr/bin/env bash
# Fills seeds/ from the repository's own test data: every small OBJ of the fixtures and assets
# with its MTL (after the 0xFF byte the load_obj target splits on), the scenes and the docs'
# examples, and the repository's images. The seeds are made afresh, not kept in git.
set -euo pipefail
cd "$(dirname "$0")"
rm -rf seeds && mkdir -p seeds/load_obj seeds/scene seeds/texture
n=0
while IFS= read -r -d '' obj; do
    [ "$(stat -c %s "$obj")" -le 65536 ] || continue
    mtl="${obj%.obj}.mtl"
    for groups in 0 1 2; do
        {
            printf "\\x0$groups"
            cat "$obj"
            if [ -f "$mtl" ]; then printf '\xff'; cat "$mtl"; fi
        } > "seeds/load_obj/$n-$groups"
    done
    n=$((n + 1))
done < <(find ../tests/fixtures ../assets -name '*.obj' -print0)
cp ../scenes/*.ron seeds/scene/
find ../assets ../docs ../tests/fixtures \( -name '*.png' -o -name '*.jpg' \) -size -256k \
    -exec cp {} seeds/texture/ \;
echo "seeds: $(ls seeds/load_obj | wc -l) OBJ, $(ls seeds/scene | wc -l) scene, $(ls seeds/texture | wc -l) image"
