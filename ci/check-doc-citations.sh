#!/usr/bin/env bash
# Fails (exit 1) when a comment or a doc cites a file that is not in the repository, listing
# file:line and the missing target; docs/architecture.md ("Citations") gives the rules.
#
#   ci/check-doc-citations.sh                 # check this checkout
#   ci/check-doc-citations.sh --root DIR      # check another git checkout
#   ci/check-doc-citations.sh --self-test     # check the checker on a scratch repository
#
# Scanned: the files git knows (tracked, plus untracked ones it does not ignore) named *.h,
# *.cpp, *.in, *.cmake, CMakeLists.txt, *.sh, *.yaml, *.yml, *.py, *.md and *.json. Markdown
# and JSON are scanned whole; in code only comments are, plus any `docs/...` name in a string
# (help texts point users at docs). A citation is a path or file name ending in .md, .h, .cpp,
# .yaml, .yml, .sh, .json, .png, .py or .cmake, or a CMakeLists.txt; it is resolved against the
# repository root, the citing file's folder and docs/ (so `method.md` means docs/method.md).
# Paths into a `shared/` folder beside the repository are always reported.
set -euo pipefail
if ! command -v python3 >/dev/null 2>&1; then
  echo "check-doc-citations: python3 is required (ci/install-deps.sh installs it)" >&2
  exit 1
fi
root=$(cd "$(dirname "$0")/.." && pwd)
exec python3 - "$root" "$@" <<'PY'
import os
import posixpath
import re
import subprocess
import sys
import tempfile

# Names that are not citations of repository files when they do not resolve. Keep each list
# short and say why a name is here; anything else that does not resolve is an error.
# Files the project's tools write (run directories, synthetic datasets, metrics, reports).
OUTPUTS = {
    "config.resolved.yaml", "stats.json", "state.json",           # unislam run
    "cam.json", "bounds.json", "synth.json",                      # unislam synth
    "traj.json", "mesh.json", "depth_l1.json", "render.json",     # unislam eval --json
    "report.md", "tables.md", "tables.json",                      # unislam demo / report
    "pareto.md", "pareto.png",                                    # unislam report --pareto
    "spec.resolved.yaml", "cells.md",                             # unislam matrix plan / report
}
# Files of other projects, named together with their project (reference scripts, compiler
# headers).
EXTERNAL = {
    "associate.py", "evaluate_ate.py", "evaluate_rpe.py",         # TUM RGB-D benchmark tools
    "eval_recon.py", "cull_mesh.py",                              # NICE-SLAM evaluation
    "avx512fintrin.h",                                            # GCC's intrinsics header
}
# Generic file names in usage lines (cmd_file.cpp stands for any subcommand source).
EXAMPLES = {"cmd_file.cpp"}
# This script: its self-test cases cite missing files on purpose.
SELF = "ci/check-doc-citations.sh"

EXT = r"(?:md|h|cpp|yaml|yml|sh|json|png|py|cmake)"
NAME = r"[A-Za-z0-9_][A-Za-z0-9_.+-]*"
# Not preceded by a path character (so `$OUT/x.md`, `/abs/x.md`, `~/x.md`, `%06d.png`, `<x>.h`
# and the middle of a longer name never match); not followed by more name (`x.h.in` is no .h).
TOKEN = re.compile(
    r"(?<![A-Za-z0-9_./~$%@<\\-])"
    r"((?:\.\.?/)*(?:" + NAME + r"/)*(?:" + NAME + r"\." + EXT + r"|CMakeLists\.txt))"
    r"(?![A-Za-z0-9_]|\.[A-Za-z0-9]|/)")
OUTSIDE = re.compile(r"(?<![A-Za-z0-9_.~$-])((?:\.\./)*shared/[A-Za-z0-9_./-]*)")
URL = re.compile(r"[A-Za-z][A-Za-z0-9+.-]*://\S+|\bwww\.\S+")

CODE_EXT = (".h", ".cpp", ".in")
HASH_EXT = (".cmake", ".sh", ".yaml", ".yml", ".py")
TEXT_EXT = (".md", ".json")


def kind(path):
    if posixpath.basename(path) == "CMakeLists.txt" or path.endswith(HASH_EXT):
        return "hash"
    if path.endswith(CODE_EXT):
        return "code"
    if path.endswith(TEXT_EXT):
        return "text"
    return None


def cpp_parts(text):
    """(line, text, is_comment) pieces of C++ source: comments, and string literals."""
    out, i, n, line = [], 0, len(text), 1
    while i < n:
        c = text[i]
        if text.startswith("//", i):
            j = text.find("\n", i)
            j = n if j < 0 else j
            out.append((line, text[i + 2:j], True))
            i = j
        elif text.startswith("/*", i):
            j = text.find("*/", i + 2)
            j = n if j < 0 else j
            for k, piece in enumerate(text[i + 2:j].split("\n")):
                out.append((line + k, piece, True))
            line += text.count("\n", i, j)
            i = j + 2
        elif c == '"':
            m = re.match(r'R"([^(\s]*)\(', text[i - 1:i + 20]) if i > 0 and text[i - 1] == "R" else None
            if m:
                end = text.find(")" + m.group(1) + '"', i)
                end = n if end < 0 else end
                for k, piece in enumerate(text[i:end].split("\n")):
                    out.append((line + k, piece, False))
                line += text.count("\n", i, end)
                i = end + len(m.group(1)) + 2
                continue
            j = i + 1
            while j < n and text[j] not in '"\n':
                j += 2 if text[j] == "\\" else 1
            out.append((line, text[i + 1:j], False))
            i = j + 1
        elif c == "'" and not (i > 0 and text[i - 1].isalnum()):  # not a digit separator
            j = i + 1
            while j < n and text[j] not in "'\n":
                j += 2 if text[j] == "\\" else 1
            i = j + 1
        else:
            if c == "\n":
                line += 1
            i += 1
    return out


def hash_parts(text):
    """(line, text, is_comment) for # languages: the comment, and the code before it."""
    out = []
    for ln, l in enumerate(text.split("\n"), 1):
        quote, cut = None, len(l)
        for k, c in enumerate(l):
            if quote:
                if c == quote and l[k - 1] != "\\":
                    quote = None
            elif c in "\"'":
                quote = c
            elif c == "#" and (k == 0 or l[k - 1] in " \t"):
                cut = k
                break
        out.append((ln, l[:cut], False))
        if cut < len(l):
            out.append((ln, l[cut + 1:], True))
    return out


def is_generic_name(token):
    """A name that stands for a family of files (DIR/x.md, frameNNNNNN.png), not one file."""
    parts = token.split("/")
    stem = parts[-1].rsplit(".", 1)[0]
    if any(re.fullmatch(r"[A-Z][A-Z0-9_]*", p) for p in parts[:-1]):
        return True                                   # DIR/report.md, ROOT/cam.json
    if len(stem) == 1 or "NNN" in stem:
        return True                                   # a.cpp, N.png, frameNNNNNN.png
    return bool(re.fullmatch(r"[A-Za-z_]*\d{2,}|\d+", stem))  # depth000041.png, 0.png


def repo_paths(root):
    run = subprocess.run(["git", "-C", root, "ls-files", "-z", "--cached", "--others", "--exclude-standard"],
                         capture_output=True)
    if run.returncode != 0:
        sys.exit("check-doc-citations: %s is not a git checkout (%s)"
                 % (root, run.stderr.decode("utf-8", "replace").strip()))
    out = run.stdout.decode("utf-8", "replace")
    files = sorted({f for f in out.split("\0") if f and os.path.isfile(os.path.join(root, f))})
    paths = set(files)
    for f in files:
        d = posixpath.dirname(f)
        while d:
            paths.add(d)
            d = posixpath.dirname(d)
    return files, paths


def resolves(token, citing, paths):
    for base in ("", posixpath.dirname(citing), "docs"):
        p = posixpath.normpath(posixpath.join(base, token))
        if not p.startswith("..") and p in paths:
            return True
    return False


def check(root):
    """List of (file, line, target, why) for citations that do not resolve."""
    files, paths = repo_paths(root)
    problems = []
    for f in files:
        k = kind(f)
        if k is None or f == SELF:
            continue
        with open(os.path.join(root, f), encoding="utf-8", errors="replace") as fh:
            text = fh.read()
        if k == "text":
            parts = [(ln, l, True) for ln, l in enumerate(text.split("\n"), 1)]
        elif k == "code":
            parts = cpp_parts(text)
        else:
            parts = hash_parts(text)
        for ln, piece, is_comment in parts:
            piece = URL.sub(" ", piece)
            for m in OUTSIDE.finditer(piece):
                problems.append((f, ln, m.group(1), "a path outside the repository"))
            for m in TOKEN.finditer(piece):
                t = m.group(1)
                if not is_comment and not t.startswith("docs/"):
                    continue
                if resolves(t, f, paths):
                    continue
                base = posixpath.basename(t)
                if base in OUTPUTS or base in EXTERNAL or base in EXAMPLES or is_generic_name(t):
                    continue
                problems.append((f, ln, t, "not in the repository"))
    return problems


def self_test():
    cases = {
        "docs/good.md": "See `docs/other.md`, other.md, ../README.md, [x](other.md), `ci/x.sh`,\n"
                        "https://example.org/design.md, `DIR/report.md`, stats.json, depth000041.png.\n",
        "docs/other.md": "Nothing cited.\n",
        "README.md": "Read docs/good.md and good.md.\n",
        "ci/x.sh": "# see docs/good.md and x.sh\necho \"$OUT/tables.md\" missing.md\n",
        "src/a.cpp": "// see good.md, src/a.h and a.h\nconst char* s = \"missing.md\";\n"
                     "const char* h = \"see docs/nothere.md\";  // and design.md\n"
                     "/* eval-protocols.md\n   and tables.md */\n",
        "src/a.h": "// the paper source shared/paper/x.txt\nint x = 1'000;  // it's method.md\n",
        "configs/c.yaml": "key: docs/not-a-comment.md  # cites ../docs/good.md and performance.md\n",
        "CMakeLists.txt": "# layers (design.md); src/CMakeLists.txt\n",
    }
    expected = {
        ("src/a.cpp", 3, "docs/nothere.md"), ("src/a.cpp", 3, "design.md"),
        ("src/a.cpp", 4, "eval-protocols.md"), ("src/a.h", 1, "shared/paper/x.txt"),
        ("src/a.h", 2, "method.md"), ("configs/c.yaml", 1, "docs/not-a-comment.md"),
        ("configs/c.yaml", 1, "performance.md"),
        ("CMakeLists.txt", 1, "design.md"), ("CMakeLists.txt", 1, "src/CMakeLists.txt"),
    }
    with tempfile.TemporaryDirectory() as d:
        subprocess.run(["git", "init", "-q", d], check=True)
        for path, body in cases.items():
            os.makedirs(os.path.join(d, posixpath.dirname(path)), exist_ok=True)
            with open(os.path.join(d, path), "w", encoding="utf-8") as fh:
                fh.write(body)
        got = {(f, ln, t) for f, ln, t, _ in check(d)}
    if got != expected:
        print("check-doc-citations self-test FAILED", file=sys.stderr)
        for x in sorted(expected - got):
            print("  missed:   %s:%d: %s" % x, file=sys.stderr)
        for x in sorted(got - expected):
            print("  spurious: %s:%d: %s" % x, file=sys.stderr)
        return 1
    print("check-doc-citations self-test: ok (%d bad citations found, no false ones)" % len(expected))
    return 0


def main(argv):
    root = argv[0]
    args = argv[1:]
    if args == ["--self-test"]:
        return self_test()
    if len(args) == 2 and args[0] == "--root":
        root = os.path.abspath(args[1])
    elif args:
        print("usage: ci/check-doc-citations.sh [--root DIR | --self-test]", file=sys.stderr)
        return 2
    problems = check(root)
    for f, ln, t, why in problems:
        print("%s:%d: cites '%s': %s" % (f, ln, t, why), file=sys.stderr)
    if problems:
        print("check-doc-citations: %d citation(s) of missing files (rules: docs/architecture.md, "
              "\"Citations\")" % len(problems), file=sys.stderr)
        return 1
    print("check-doc-citations: ok")
    return 0


sys.exit(main(sys.argv[1:]))
PY
