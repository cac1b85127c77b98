#!/usr/bin/python3
"""The committed reference pages are what the program prints (docs/reference/).

Usage: reference_check.py BLOCKSIM_EXE SOURCE_DIR
Fails with the difference and the command that regenerates them.
"""
import difflib
import subprocess
import sys
from pathlib import Path

exe, src = sys.argv[1], Path(sys.argv[2])
pages = {"docs/reference/blocks.md": [exe, "blocks", "--markdown"]}
failed = False
for page, command in pages.items():
    printed = subprocess.run(command, check=True, capture_output=True, text=True).stdout
    committed = (src / page).read_text() if (src / page).exists() else ""
    if printed != committed:
        failed = True
        diff = difflib.unified_diff(committed.splitlines(), printed.splitlines(), page + " (committed)",
                                    " ".join(command[1:]) + " (printed)", lineterm="")
        print("\n".join(list(diff)[:60]))
        print(page + " differs from what the program prints: run bash scripts/generate_reference.sh")
    else:
        print("ok   " + page)
sys.exit(1 if failed else 0)
