#!/usr/bin/python3
"""Validates diagrams against `blocksim schema` with a real JSON Schema validator.

Usage: schema_check.py BLOCKSIM_EXE SOURCE_DIR [PLUGIN...]  (plugins: for examples/)

1. The schema itself is valid draft 2020-12.
2. Every shipped diagram (diagrams/, diagrams/subsystems/, examples/, tests/subsystems/)
   passes it.
3. Bad diagrams whose fault the schema can see (wrong keys, types, ranges, unknown block
   types and parameters, text with control characters) fail it.
4. The example parameters `blocksim blocks` shows each type's ports for pass it.
5. The validator's best error for a misspelled parameter, a value out of range, an
   unknown type names the bad key.
Prints one line per file and 'N passed, N failed' at the end; exits 1 on any failure.
"""
import glob
import json
import os
import subprocess
import sys

import jsonschema

exe, src, plugins = sys.argv[1], sys.argv[2], sys.argv[3:]
command = [exe, "schema"] + [a for p in plugins for a in ("--plugin", p)]
schema = json.loads(subprocess.run(command, check=True, capture_output=True, text=True).stdout)
validator_class = jsonschema.validators.validator_for(schema)
assert validator_class is jsonschema.Draft202012Validator, validator_class
validator_class.check_schema(schema)
validator = validator_class(schema)

# Bad diagrams of tests/bad_diagrams/ that break the schema (others need the loader:
# wiring, sizes, loops, positive definiteness, files).
SCHEMA_VISIBLE = [
    "block_missing_type", "block_name_bad_characters", "block_name_not_string", "block_not_object",
    "block_unknown_key", "blocks_not_array", "connection_missing_to", "connection_not_object",
    "connections_not_array", "format_version", "atol_negative", "dt_zero", "unknown_block_type",
    "unknown_parameter", "param_bad_choice", "param_infinity_as_string", "param_nan_as_string",
    "param_number_for_string", "param_out_of_range", "param_string_for_bool", "param_string_for_number",
    "params_not_object", "plot_title_newline_shell_escape", "plot_ylabel_carriage_return",
    "plot_label_control_character", "plot_label_not_string", "name_with_newline", "name_not_string",
    "subsystem_not_json_file", "missing_blocks", "missing_name", "max_steps_fractional", "rtol_zero",
    "output_interval_negative", "simulation_not_object", "top_level_array", "top_level_string",
    "unknown_top_level_key", "unknown_simulation_key", "unknown_solver", "log_entry_bad", "output_bad",
]

passed = failed = 0


def report(ok, what):
    global passed, failed
    print(("ok   " if ok else "FAIL ") + what)
    if ok:
        passed += 1
    else:
        failed += 1


good = []
for pattern in ["diagrams/*.json", "diagrams/stiff/*.json", "diagrams/subsystems/*.json", "examples/*/*.json", "tests/subsystems/*.json"]:
    good += sorted(glob.glob(os.path.join(src, pattern)))
assert len(good) >= 15, good
for f in good:
    with open(f) as fh:
        errors = sorted(validator.iter_errors(json.load(fh)), key=lambda e: list(e.absolute_path))
    report(not errors, os.path.relpath(f, src) + ("" if not errors else ": " + "; ".join(
        "/".join(map(str, e.absolute_path)) + ": " + e.message[:200] for e in errors[:3])))

bad_dir = os.path.join(src, "tests", "bad_diagrams")
missing = [n for n in SCHEMA_VISIBLE if not os.path.exists(os.path.join(bad_dir, n + ".json"))]
for n in SCHEMA_VISIBLE:
    path = os.path.join(bad_dir, n + ".json")
    if not os.path.exists(path):
        continue
    with open(path) as fh:
        doc = json.load(fh)
    report(not validator.is_valid(doc), "rejected: tests/bad_diagrams/" + n + ".json")
report(not missing, "every listed bad diagram exists (missing: %s)" % missing)

# 4. Each block type with the parameters `blocks` shows its ports for (the defaults and the
#    examples of those without one) is a valid block of a diagram.
types = json.loads(subprocess.run(command[:1] + ["blocks", "--json"] + command[2:], check=True,
                                  capture_output=True, text=True).stdout)
for t in (t for t in types if "note" not in t):  # from_file: no file, no example
    doc = {"name": "example", "blocks": [{"name": "b", "type": t["type"], "params": t["ports_for"]}]}
    errors = list(validator.iter_errors(doc))
    report(not errors, "example parameters of " + t["type"] + ("" if not errors else ": " + errors[0].message[:200]))

# 5. A validator's best error names the bad key (an if/then per block type, not a oneOf
#    over the types, whose error would be "not valid under any of the given schemas").
POINTED = {
    "unknown_parameter": ("blocks/0/params", "'valeu' was unexpected"),
    "param_out_of_range": ("blocks/0/params/tau_r", "minimum"),
    "unknown_block_type": ("blocks/0/type", "'warp_drive' is not one of"),
    "param_string_for_number": ("blocks/0/params/time", "'soon' is not of type 'number'"),
}
for n, (where, what) in POINTED.items():
    with open(os.path.join(bad_dir, n + ".json")) as fh:
        best = jsonschema.exceptions.best_match(validator.iter_errors(json.load(fh)))
    at = "/".join(map(str, best.absolute_path))
    report(at == where and what in best.message,
           "best error of %s at %s: %s" % (n, at, best.message[:120]))

print("%d passed, %d failed" % (passed, failed))
sys.exit(1 if failed else 0)
