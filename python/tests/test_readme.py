"""The README's Python example runs as printed (executed from the repository root)."""
import os
import re
import subprocess
import sys

from conftest import SOURCE


def test_the_readme_python_example_runs(tmp_path):
    text = (SOURCE / "README.md").read_text()
    section = text[text.index("### From Python"):]
    section = section[:section.index("\n## ")]
    code = "\n".join(re.findall(r"```python\n(.*?)```", section, re.S))
    # Run from a copy's point of view: the diagrams of the source tree, results in tmp_path.
    code = code.replace('"diagrams/', '"%s/diagrams/' % SOURCE).replace('"results/', '"%s/results/' % tmp_path)
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=dict(os.environ),
                       cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    lines = p.stdout.split("\n")
    assert lines[0].startswith("True ") and lines[0].endswith(" bdf"), lines
    assert lines[1] == "True False"
    assert lines[2] == "set plant.m9=1", lines
    assert lines[3] == "[35, 70]" and lines[4] == "(10, 10) True", lines
    assert lines[5] == "0.8647", lines  # the lag's step response, 1 - exp(-1 / 0.5)
    assert (tmp_path / "results" / "py_fig5" / "signals.h5").exists()
