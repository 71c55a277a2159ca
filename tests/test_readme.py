"""The README's example runs as written (keeps the front page true)."""

import re
from pathlib import Path


def test_readme_python_example_runs():
    readme = (Path(__file__).parents[1] / "README.md").read_text()
    code = re.findall(r"```python\n(.*?)```", readme, re.S)[0]
    namespace: dict = {}
    exec(compile(code, "README.md", "exec"), namespace)
    assert namespace["step"].last()
    assert len(namespace["team"].body_plugin[namespace["team"].body_plugin >= 0]) == 5
