#!/usr/bin/env python3
"""Self test of check_docs.py: pages that say what their commands print pass,
and each kind of drift (a changed line, a missing figure, a failing command,
a broken link or path, a misplaced marker) fails, so the docs check cannot
pass by checking nothing.

usage: check_docs_selftest.py  (exits 0 when every case behaves)
"""

import os
import subprocess
import sys
import tempfile

CHECKER = os.path.join(os.path.dirname(os.path.abspath(__file__)),
                       "check_docs.py")

FAKE = """#!/bin/sh
# fakecmd: prints a table, a timing and what the checker's directory holds.
case "$1" in
  table)
    echo "header"
    echo "rmse 0.3506 m, 1,234 poses"
    echo "took 12.5 ms"
    echo "footer" ;;
  env)
    echo "addr=${SIGMAD_ADDR:-unset} token=${SIGMAD_TOKEN:-unset}"
    [ -f data/marker.txt ] && echo "data resolves"
    [ -x build/bin/fakecmd ] && echo "build/bin resolves" ;;
  count)
    n=$(cat "$2" 2>/dev/null || echo 0); n=$((n + 1)); echo $n > "$2"
    echo "run $n" ;;
  fail) echo "partial"; exit 3 ;;
esac
"""

GOOD = """# A page

Says what it holds. [The other page](other.md#a-section), [data](../data/marker.txt),
`data/marker.txt` and ![a figure](fig.svg).

<!-- check: fakecmd table | vary: \\d+\\.\\d+ ms -->
```text
header
rmse 0.3506 m, 1,234 poses
took 99.9 ms
footer
```

<!-- check: fakecmd table | lines: /rmse/,/took/ | vary: took .* -->
```text
rmse 0.3506 m, 1,234 poses
took whatever
```

<!-- check: fakecmd table -->
```text
header
...
footer
```

<!-- check-figures: fakecmd table | vary: \\| [\\d.]+ s \\|$ -->
| what | value | time |
| --- | --- | --- |
| rmse | 0.3506 | 4.5 s |
| poses | 1,234 | 7 s |

<!-- check-figures: fakecmd table | lines: /rmse/,/rmse/ | match: rounded -->
The rmse rounds to 0.351 m, or 0.35 m; 1,234 poses.

<!-- check-figures: fakecmd table | match: rounded | vary: \(measured[^)]*\) -->
Of 1,234 poses, 35 % (measured once, by hand, as 99.9 and
77.7) fit.

<!-- timing: fakecmd table -->
It took 12.5 ms here, and about 3 s on a slower machine.

<!-- check: fakecmd env -->
```text
addr=unset token=unset
data resolves
build/bin resolves
```

<!-- script: walk.sh -->
```sh
fakecmd table | grep rmse
```

<!-- check: bash walk.sh -->
```text
rmse 0.3506 m, 1,234 poses
```

<!-- check: fakecmd count COUNTER -->
```text
run 1
```

<!-- check: fakecmd table | ci: skip -->
```text
only with --all, and wrong
```
"""

OTHER = """# Other

## A section

<!-- check: fakecmd count COUNTER -->
```text
run 1
```
"""

BAD_CASES = {
    "a changed line": """# Bad
<!-- check: fakecmd table -->
```text
header
rmse 0.3507 m, 1,234 poses
took 12.5 ms
footer
```
""",
    "a figure the output lacks": """# Bad
<!-- check-figures: fakecmd table -->
| rmse | 0.3506 | 1,235 |
""",
    "a rounded figure that does not round so": """# Bad
<!-- check-figures: fakecmd table | match: rounded -->
The rmse is 0.352 m.
""",
    "a percentage that is no fraction of the output": """# Bad
<!-- check-figures: fakecmd table | match: rounded -->
Of them, 36 % fit.
""",
    "a figure outside the lines compared": """# Bad
<!-- check-figures: fakecmd table | lines: /rmse/,/rmse/ -->
It took 12.5 ms.
""",
    "a failing command": """# Bad
<!-- check: fakecmd fail -->
```text
partial
```
""",
    "a broken link": """# Bad
[gone](missing.md)
""",
    "a broken anchor": """# Bad
[gone](other.md#no-such-section)
""",
    "a broken repo path": """# Bad
See `tests/no_such_file.cpp`.
""",
    "a check marker before a paragraph": """# Bad
<!-- check: fakecmd table -->
header
""",
    "a missing ellipsis tail": """# Bad
<!-- check: fakecmd table -->
```text
header
...
rmse 0.3506 m, 1,234 poses
```
""",
    "a vary that does not cover a change": """# Bad
<!-- check: fakecmd table | vary: took -->
```text
header
rmse 0.3506 m, 1,234 poses
took 12.6 ms
footer
```
""",
}


def write(path, text, mode=None):
  os.makedirs(os.path.dirname(path), exist_ok=True)
  with open(path, "w") as f:
    f.write(text)
  if mode:
    os.chmod(path, mode)


def run(repo, bindir, pages, extra=()):
  env = dict(os.environ, SIGMAD_ADDR="127.0.0.1:1", SIGMAD_TOKEN="secret")
  p = subprocess.run([sys.executable, CHECKER, repo, bindir] + pages +
                     list(extra), capture_output=True, text=True, env=env)
  return p.returncode, p.stdout + p.stderr


def main():
  failures = []
  with tempfile.TemporaryDirectory() as tmp:
    repo = os.path.join(tmp, "repo")
    bindir = os.path.join(tmp, "bin")
    write(os.path.join(bindir, "fakecmd"), FAKE, 0o755)
    write(os.path.join(repo, "data", "marker.txt"), "x\n")
    os.makedirs(os.path.join(repo, "scripts"))
    counter = os.path.join(tmp, "counter")
    write(os.path.join(repo, "docs", "good.md"),
          GOOD.replace("COUNTER", counter))
    write(os.path.join(repo, "docs", "other.md"),
          OTHER.replace("COUNTER", counter))
    write(os.path.join(repo, "docs", "fig.svg"), "<svg/>\n")

    rc, out = run(repo, bindir, ["docs/good.md", "docs/other.md"],
                  ["--cache-dir", os.path.join(tmp, "cache")])
    if rc != 0 or "0 failed, 1 skipped" not in out:
      failures.append("the matching pages failed:\n" + out)
    # The shared command ran once for both pages.
    with open(counter) as f:
      if f.read().strip() != "1":
        failures.append("a command shared by two pages ran twice")
    if "12.5 ms" not in out:
      failures.append("a timing's output was not printed:\n" + out)

    rc, out = run(repo, bindir, ["docs/good.md"], ["--all"])
    if rc != 1 or "only with --all, and wrong" not in out:
      failures.append("--all did not run and fail the ci: skip check:\n" + out)

    for name, text in BAD_CASES.items():
      write(os.path.join(repo, "docs", "bad.md"), text)
      rc, out = run(repo, bindir, ["docs/bad.md"])
      if rc != 1 or "1 failed" not in out:
        failures.append("%s passed (rc %d):\n%s" % (name, rc, out))
      if name == "a changed line" and "+rmse 0.3506 m" not in out:
        failures.append("a changed line printed no diff:\n" + out)
  for f in failures:
    print("FAIL " + f)
  print("selftest: %d passed, %d failed" %
        (3 + len(BAD_CASES) - len(failures), len(failures)))
  return 1 if failures else 0


if __name__ == "__main__":
  sys.exit(main())
