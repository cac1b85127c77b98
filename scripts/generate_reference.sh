#!/bin/bash
# Writes the generated reference pages of docs/reference/ from the program itself:
#   bash scripts/generate_reference.sh [BLOCKSIM_EXE]   (default: build/blocksim)
# The test Docs.ReferenceIsGenerated fails when the committed pages differ.
set -euo pipefail
cd "$(dirname "$0")/.."
exe=${1:-build/blocksim}
"$exe" blocks --markdown > docs/reference/blocks.md
echo "wrote docs/reference/blocks.md"
