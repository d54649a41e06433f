#!/usr/bin/env python3
"""Checks that README.md and docs/*.md say what today's binaries print.

usage: check_docs.py REPO BINDIR [PAGE...] [--all] [--cache-dir DIR]
                     [--report-uncovered]

Markers (HTML comments on lines of their own, outside code blocks; a marker
may span lines, which are joined with spaces):

  <!-- check: COMMAND -->           the next fenced block holds COMMAND's
                                    stdout verbatim (trailing blanks aside)
  <!-- check-figures: COMMAND -->   every number in the next table, paragraph
                                    or fenced block appears as a number in
                                    COMMAND's stdout
  <!-- timing: COMMAND -->          COMMAND runs and its output is printed,
                                    never compared (timings, throughputs)
  <!-- script: NAME -->             the next fenced block is written as the
                                    file NAME into the directory of every
                                    command that names it (on any page)

Options follow the command, each after " | ":
  lines: A,B        compare only that part of the output: A and B are /regex/
                    (the first line matching, B searched from A on), a line
                    number, or $ (the last line); as sed's A,B
  vary: REGEX       (may repeat) matches in both the page and the output are
                    replaced by a placeholder before comparing (times,
                    throughputs, temporary paths), line by line; in
                    check-figures the numbers inside matches (in the block
                    as a whole: a match may span lines) are not looked for
  output: both      compare stderr + stdout instead of stdout alone
  match: rounded    (check-figures) a page's number also matches an output
                    number that rounds to it at the page's last digit (0.54
                    matches 0.5412), and a percentage a fraction (19–23 %
                    matches 0.188 and 0.232): for prose that rounds what a
                    command prints in full; narrow the output with lines:
  ci: skip          run only with --all (the page says how long it takes)
  timeout: SECONDS  (default 900)

In a check block a line holding only "..." stands for any number of lines.

Each command runs once (identical commands on several pages share one run,
across processes too with --cache-dir) in a fresh temporary directory that
holds symlinks data -> REPO/data, scripts -> REPO/scripts and
build/bin -> BINDIR, so the commands' default paths resolve and nothing is
written into the repo; PATH starts with BINDIR; SIGMAD_ADDR, SIGMAD_TOKEN
and SIGMAD_TOKEN_FILE are unset.

Every relative link and image of a page, and every repo path it names in
backticks (common/..., server/..., tests/...), must exist.

Prints a unified diff per mismatch, then "N passed, N failed, N skipped";
exits 1 on any failure.
"""

import difflib
import fcntl
import hashlib
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time

KINDS = ("check", "check-figures", "timing", "script")
OPTION_KEYS = ("lines", "vary", "output", "ci", "timeout", "match")
PLACEHOLDER = "<vary>"
# A number token: not glued to a letter, digit, underscore or point before
# it, so "Plaza1" and "d1" hold none; thousands commas, a decimal part and an
# exponent belong to it (taken whole, never cut short), a unit may follow
# ("12.5ms" is 12.5).
NUMBER = re.compile(
    r"(?<![\w.])(?>(\d{1,3}(?:,\d{3})+(?!\d)|\d+)(\.\d+)?([eE][-+]?\d+)?)")
# Repo paths named in backticks that must exist.
REPO_DIRS = ("common/", "server/", "client/", "proto-json/", "tests/",
             "scripts/", "docker/", "examples/", "data/", "docs/")


class PageError(Exception):
  pass


class Marker:
  def __init__(self, page, line, kind, body):
    self.page = page
    self.line = line
    self.kind = kind
    self.command = ""
    self.lines = None
    self.vary = []
    self.output = "stdout"
    self.ci_skip = False
    self.timeout = 900
    self.rounded = False
    self.block = None  # list of lines of its target
    self.block_line = None
    self.fenced = False
    self._parse(body)

  def where(self):
    return "%s:%d" % (self.page, self.line)

  def _parse(self, body):
    keys = "|".join(OPTION_KEYS)
    parts = re.split(r"\s\|\s*(?=(?:%s):)" % keys, " " + body + " ")
    self.command = parts[0].strip()
    if not self.command:
      raise PageError("%s: %s marker without a command" % (self.where(), self.kind))
    for part in parts[1:]:
      key, value = part.split(":", 1)
      value = value.strip()
      if key == "lines":
        self.lines = value
      elif key == "vary":
        try:
          self.vary.append(re.compile(value, re.MULTILINE))
        except re.error as e:
          raise PageError("%s: bad vary regex %r: %s" % (self.where(), value, e))
      elif key == "output":
        if value not in ("stdout", "both"):
          raise PageError("%s: output is stdout or both" % self.where())
        self.output = value
      elif key == "ci":
        if value != "skip":
          raise PageError("%s: ci takes skip" % self.where())
        self.ci_skip = True
      elif key == "match":
        if value != "rounded":
          raise PageError("%s: match takes rounded" % self.where())
        self.rounded = True
      elif key == "timeout":
        self.timeout = float(value)


def parse_page(text, page):
  """Returns (markers, blocks): markers with their targets, and every block
  of the page (for the uncovered report) as (line, kind, lines, covered)."""
  lines = text.split("\n")
  markers = []
  blocks = []
  i = 0
  pending = []  # markers waiting for their target, all get the next block
  fence = None
  block_start = None
  block_lines = []

  def close_block(kind, start, content):
    nonlocal pending
    for marker in pending:
      marker.block = content
      marker.block_line = start + 1
      marker.fenced = kind == "fence"
    blocks.append((start + 1, kind, content, bool(pending)))
    pending = []

  while i < len(lines):
    line = lines[i]
    if fence is not None:
      if line.strip().startswith(fence) and line.strip().strip(fence[0]) == "":
        close_block("fence", block_start, block_lines)
        fence = None
      else:
        block_lines.append(line)
      i += 1
      continue
    stripped = line.strip()
    m = re.match(r"^(`{3,}|~{3,})", stripped)
    if m:
      fence = m.group(1)
      block_start = i + 1
      block_lines = []
      i += 1
      continue
    if stripped.startswith("<!--"):
      start = i
      body = stripped
      while "-->" not in body and i + 1 < len(lines):
        i += 1
        body += " " + lines[i].strip()
      mm = re.match(r"^<!--\s*(%s):(.*?)-->\s*$" % "|".join(KINDS), body)
      if mm:
        marker = Marker(page, start + 1, mm.group(1), mm.group(2).strip())
        pending.append(marker)
        markers.append(marker)
      i += 1
      continue
    if stripped == "":
      i += 1
      continue
    # A paragraph or table: lines up to a blank one, a fence or a marker.
    start = i
    content = []
    while i < len(lines) and lines[i].strip() != "" and \
        not re.match(r"^(`{3,}|~{3,})", lines[i].strip()) and \
        not lines[i].strip().startswith("<!--"):
      content.append(lines[i])
      i += 1
    for marker in pending:
      if marker.kind in ("check", "script"):
        raise PageError("%s: %s marker not followed by a fenced block" %
                        (marker.where(), marker.kind))
    close_block("table" if content[0].lstrip().startswith("|") else "text",
                start, content)
  if fence is not None:
    raise PageError("%s:%d: fenced block never closed" % (page, block_start))
  if pending:
    raise PageError("%s: marker with nothing after it" % pending[0].where())
  return markers, blocks


def github_anchor(heading):
  slug = heading.strip().lower()
  slug = re.sub(r"[^\w\- ]", "", slug)
  return slug.replace(" ", "-")


def page_anchors(text):
  anchors = set()
  fence = None
  for line in text.split("\n"):
    m = re.match(r"^(`{3,}|~{3,})", line.strip())
    if m:
      fence = None if fence else m.group(1)
      continue
    if fence is None:
      h = re.match(r"^#{1,6}\s+(.*?)\s*#*\s*$", line)
      if h:
        base = github_anchor(re.sub(r"[`*_]", "", h.group(1)))
        anchor, n = base, 1
        while anchor in anchors:
          anchor = "%s-%d" % (base, n)
          n += 1
        anchors.add(anchor)
  return anchors


def strip_code(text):
  """The page without its fenced blocks (links there are not links)."""
  out, fence = [], None
  for line in text.split("\n"):
    m = re.match(r"^(`{3,}|~{3,})", line.strip())
    if m:
      fence = None if fence else m.group(1)
      out.append("")
      continue
    out.append("" if fence else line)
  return out


def check_links(repo, page, text):
  """Returns the list of problems with the page's links and paths."""
  problems = []
  page_dir = os.path.dirname(os.path.join(repo, page))
  lines = strip_code(text)
  for n, line in enumerate(lines, 1):
    targets = re.findall(r"\]\(\s*<?([^)\s>]+)>?(?:\s+\"[^\"]*\")?\s*\)", line)
    targets += re.findall(r"<img[^>]*\ssrc=\"([^\"]+)\"", line)
    for target in targets:
      if re.match(r"^[a-z][a-z0-9+.-]*:", target):
        continue  # a URL
      path, _, anchor = target.partition("#")
      full = os.path.normpath(os.path.join(page_dir, path)) if path else \
          os.path.join(repo, page)
      if not os.path.exists(full):
        problems.append("%s:%d: link %s: no such file" % (page, n, target))
        continue
      if anchor and full.endswith(".md"):
        with open(full, encoding="utf-8") as f:
          if anchor not in page_anchors(f.read()):
            problems.append("%s:%d: link %s: no heading #%s there" %
                            (page, n, target, anchor))
    # Repo paths in inline code, outside links.
    for code in re.findall(r"`([^`\s]+)`", line):
      code = code.rstrip(".,;:")
      if code.startswith(REPO_DIRS) and re.match(r"^[\w./-]+$", code) and \
          "*" not in code and "<" not in code:
        if not os.path.exists(os.path.join(repo, code)):
          problems.append("%s:%d: path %s: no such file in the repo" %
                          (page, n, code))
  return problems


def bin_fingerprint(bindir):
  parts = []
  for name in sorted(os.listdir(bindir)):
    st = os.stat(os.path.join(bindir, name))
    parts.append("%s %d %d" % (name, st.st_size, st.st_mtime_ns))
  return "\n".join(parts)


class Runner:
  """Runs each command once; with a cache dir, once across processes."""

  def __init__(self, repo, bindir, cache_dir):
    self.repo = repo
    self.bindir = bindir
    self.cache_dir = cache_dir
    self.memo = {}
    self.fingerprint = bin_fingerprint(bindir)
    if cache_dir:
      os.makedirs(cache_dir, exist_ok=True)

  def run(self, command, scripts, timeout):
    key_text = json.dumps([command, sorted(scripts.items()), self.fingerprint])
    key = hashlib.sha256(key_text.encode()).hexdigest()[:24]
    if key in self.memo:
      return dict(self.memo[key], cached=True)
    if not self.cache_dir:
      result = self._execute(command, scripts, timeout)
    else:
      entry = os.path.join(self.cache_dir, key + ".json")
      with open(os.path.join(self.cache_dir, key + ".lock"), "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        if os.path.exists(entry):
          with open(entry) as f:
            result = dict(json.load(f), cached=True)
        else:
          result = self._execute(command, scripts, timeout)
          with open(entry + ".tmp", "w") as f:
            json.dump(result, f)
          os.rename(entry + ".tmp", entry)
    self.memo[key] = result
    return result

  def _execute(self, command, scripts, timeout):
    work = tempfile.mkdtemp(prefix="sigmad-docs-")
    try:
      for name in ("data", "scripts"):
        os.symlink(os.path.join(self.repo, name), os.path.join(work, name))
      os.makedirs(os.path.join(work, "build"))
      os.symlink(self.bindir, os.path.join(work, "build", "bin"))
      for name, content in scripts.items():
        with open(os.path.join(work, name), "w") as f:
          f.write(content)
      env = dict(os.environ)
      for var in ("SIGMAD_ADDR", "SIGMAD_TOKEN", "SIGMAD_TOKEN_FILE"):
        env.pop(var, None)
      env["PATH"] = self.bindir + os.pathsep + env.get("PATH", "")
      start = time.monotonic()
      try:
        p = subprocess.run(["bash", "-c", command], cwd=work, env=env,
                           stdin=subprocess.DEVNULL, capture_output=True,
                           timeout=timeout)
        out, err, rc = p.stdout, p.stderr, p.returncode
      except subprocess.TimeoutExpired as e:
        out, err, rc = e.stdout or b"", (e.stderr or b"") + \
            b"\n(timed out after %d s)" % timeout, -1
      return {"stdout": out.decode("utf-8", "replace"),
              "stderr": err.decode("utf-8", "replace"), "rc": rc,
              "seconds": time.monotonic() - start, "cached": False}
    finally:
      shutil.rmtree(work, ignore_errors=True)


def normalize(lines):
  out = [l.rstrip() for l in lines]
  while out and out[-1] == "":
    out.pop()
  while out and out[0] == "":
    out.pop(0)
  return out


def apply_vary(lines, vary):
  for rx in vary:
    lines = [rx.sub(PLACEHOLDER, l) for l in lines]
  return lines


def address(spec, lines, start):
  spec = spec.strip()
  if spec == "$":
    return len(lines) - 1
  if re.match(r"^\d+$", spec):
    return int(spec) - 1
  m = re.match(r"^/(.*)/$", spec)
  if not m:
    raise PageError("bad lines address %r" % spec)
  rx = re.compile(m.group(1))
  for i in range(start, len(lines)):
    if rx.search(lines[i]):
      return i
  return None


def select_lines(spec, lines):
  if spec is None:
    return lines
  m = re.match(r"^\s*(/(?:[^/\\]|\\.)*/|\d+|\$)\s*,\s*(/(?:[^/\\]|\\.)*/|\d+|\$)\s*$",
               spec)
  if not m:
    raise PageError("bad lines: %r (A,B with /regex/, N or $)" % spec)
  a = address(m.group(1), lines, 0)
  if a is None:
    return []
  b = address(m.group(2), lines, a)
  if b is None:
    return lines[a:]
  return lines[a:b + 1]


def match_with_ellipsis(expected, actual):
  """expected may hold "..." lines, each standing for any run of lines."""
  segments, current = [], []
  for line in expected:
    if line.strip() == "...":
      segments.append(current)
      current = []
    else:
      current.append(line)
  segments.append(current)
  if len(segments) == 1:
    return expected == actual
  first, last, middle = segments[0], segments[-1], segments[1:-1]
  if actual[:len(first)] != first:
    return False
  pos = len(first)
  end = len(actual) - len(last)
  if end < pos or (last and actual[end:] != last):
    return False
  for seg in middle:
    found = None
    for j in range(pos, end - len(seg) + 1):
      if actual[j:j + len(seg)] == seg:
        found = j
        break
    if found is None:
      return False
    pos = found + len(seg)
  return True


def numbers(text):
  found = []
  for m in NUMBER.finditer(text):
    found.append(m.group(1).replace(",", "") + (m.group(2) or "") +
                 (m.group(3) or ""))
  return found


def rounds_to_one_of(token, got, scale=1.0):
  """Whether one of the output's numbers, times scale, rounds to token at
  its last digit."""
  m = re.match(r"^(\d+)(?:\.(\d+))?(?:[eE]([-+]?\d+))?$", token)
  decimals = len(m.group(2) or "") - int(m.group(3) or 0)
  value = float(token)
  tolerance = 0.5 * 10.0 ** -decimals * (1 + 1e-9)
  return any(abs(scale * float(g) - value) <= tolerance for g in got)


PERCENT_RUN = re.compile(
    r"[\d.,]+(?:\s*(?:–|-|/|to)\s*[\d.,]+)*\s*%")


def percent_numbers(text):
  """The number tokens that are percentages: "15 / 22 / 26 %" gives three."""
  found = set()
  for m in PERCENT_RUN.finditer(text):
    found.update(numbers(m.group(0)))
  return found


def output_of(marker, result):
  text = result["stdout"]
  if marker.output == "both":
    text = result["stderr"] + text
  return text


def check_marker(marker, result):
  """Returns (ok, report lines)."""
  report = []
  if result["rc"] != 0:
    report.append("command exited %s" % result["rc"])
    report += ["  stderr: " + l for l in result["stderr"].splitlines()[-15:]]
    return False, report
  actual_all = output_of(marker, result).split("\n")
  if marker.kind == "check":
    actual = normalize(apply_vary(select_lines(marker.lines, actual_all),
                                  marker.vary))
    expected = normalize(apply_vary(marker.block, marker.vary))
    if match_with_ellipsis(expected, actual):
      return True, report
    report += list(difflib.unified_diff(
        expected, actual, "%s:%d (page)" % (marker.page, marker.block_line),
        "output of: " + marker.command, lineterm=""))
    return False, report
  # check-figures
  # On the block as a whole, so that a vary may span lines.
  text = "\n".join(marker.block)
  for rx in marker.vary:
    text = rx.sub(PLACEHOLDER, text)
  got = set(numbers("\n".join(select_lines(marker.lines, actual_all))))
  percents = percent_numbers(text)
  missing = [n for n in numbers(text) if n not in got and
             not (marker.rounded and rounds_to_one_of(n, got)) and
             not (marker.rounded and n in percents and
                  rounds_to_one_of(n, got, 100.0))]
  if not missing:
    return True, report
  report.append("numbers on the page (line %d on) not in the output: %s" %
                (marker.block_line, " ".join(missing)))
  report += ["  output: " + l for l in actual_all[:60]]
  return False, report


FIGURE = re.compile(r"\d[\d,]*\.\d+|\d+(?:,\d{3})*\s*(?:%|ms|µs|us|s\b|MB|GB|kB|KB|req/s|×)")


def report_uncovered(page, blocks):
  for line, kind, content, covered in blocks:
    if covered:
      continue
    text = "\n".join(content)
    figures = FIGURE.findall(text)
    if figures:
      print("uncovered %s:%d (%s): %s" % (page, line, kind,
                                           " ".join(figures[:12]) +
                                           (" ..." if len(figures) > 12 else "")))


def collect_scripts(repo, pages):
  """The script blocks of every page, by name (a page's errors are reported
  when that page is checked)."""
  scripts = {}
  for page in pages:
    path = os.path.join(repo, page)
    if not os.path.exists(path):
      continue
    with open(path, encoding="utf-8") as f:
      try:
        markers, _ = parse_page(f.read(), page)
      except PageError:
        continue
    for m in markers:
      if m.kind == "script":
        scripts[m.command] = "\n".join(m.block) + "\n"
  return scripts


def main(argv):
  args = [a for a in argv if not a.startswith("--")]
  flags = [a for a in argv if a.startswith("--")]
  run_all = "--all" in flags
  uncovered = "--report-uncovered" in flags
  cache_dir = None
  if "--cache-dir" in argv:
    cache_dir = argv[argv.index("--cache-dir") + 1]
    args.remove(cache_dir)
  if len(args) < 2:
    print(__doc__)
    return 2
  repo, bindir = os.path.abspath(args[0]), os.path.abspath(args[1])
  all_pages = ["README.md"] + sorted(
      "docs/" + f for f in os.listdir(os.path.join(repo, "docs"))
      if f.endswith(".md"))
  pages = args[2:] or all_pages
  scripts = collect_scripts(repo, all_pages)
  runner = Runner(repo, bindir, cache_dir)
  passed = failed = skipped = 0
  for page in pages:
    with open(os.path.join(repo, page), encoding="utf-8") as f:
      text = f.read()
    problems = check_links(repo, page, text)
    for p in problems:
      print("FAIL " + p)
    failed += len(problems)
    passed += 1 if not problems else 0
    try:
      markers, blocks = parse_page(text, page)
    except PageError as e:
      print("FAIL %s" % e)
      failed += 1
      continue
    if uncovered:
      report_uncovered(page, blocks)
    for m in markers:
      if m.kind == "script":
        continue
      if m.ci_skip and not run_all:
        print("SKIP %s %s: %s (ci: skip; --all runs it)" %
              (m.where(), m.kind, m.command))
        skipped += 1
        continue
      used = {k: v for k, v in scripts.items() if k in m.command}
      try:
        result = runner.run(m.command, used, m.timeout)
        took = "%.1f s%s" % (result["seconds"],
                             ", cached" if result["cached"] else "")
        if m.kind == "timing":
          ok = result["rc"] == 0
          print("%s %s timing: %s (%s)" % ("RAN " if ok else "FAIL",
                                            m.where(), m.command, took))
          for l in output_of(m, result).rstrip("\n").split("\n"):
            print("  | " + l)
          if not ok:
            print("  command exited %s" % result["rc"])
            for l in result["stderr"].splitlines()[-15:]:
              print("  stderr: " + l)
        else:
          ok, report = check_marker(m, result)
          print("%s %s %s: %s (%s)" % ("PASS" if ok else "FAIL", m.where(),
                                        m.kind, m.command, took))
          for l in report:
            print("  " + l)
      except PageError as e:
        ok = False
        print("FAIL %s: %s" % (m.where(), e))
      if ok:
        passed += 1
      else:
        failed += 1
  print("docs: %d passed, %d failed, %d skipped" % (passed, failed, skipped))
  return 1 if failed else 0


if __name__ == "__main__":
  sys.exit(main(sys.argv[1:]))
