"""Print the requirements of one optional-dependency group of pyproject.toml, one per line.

`make install-test` installs the test group with these, so that the project itself (and its
compiled hot path) is built once, by `make install`, not a second time by `pip install -e .[test]`.
"""

import sys
import tomllib
from pathlib import Path

group = sys.argv[1] if len(sys.argv) > 1 else "test"
project = tomllib.loads(Path("pyproject.toml").read_text(encoding="utf-8"))["project"]
print("\n".join(project["optional-dependencies"][group]))
