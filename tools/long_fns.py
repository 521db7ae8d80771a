#!/usr/bin/env python3
"""List the Rust functions longer than N lines (issue #16, point 4).

A function's length is counted from the line of its `fn` keyword to the line of its closing brace.
Left out: items under `#[cfg(test)]` (test modules and test-only functions) and the generated
blocks of `src/standard/` (between `// BEGIN GENERATED` and `// END GENERATED`).

Usage:
    tools/long_fns.py [--max N] [PATH ...]    default: --max 100, PATH src

Prints one line per function over N lines, longest first (`LINES path:line name`), and exits 1 if
there is any, 0 if there is none.
"""

import argparse
import os
import re
import sys

IDENT = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")


def mask(text):
    """Return `text` with comments, strings and char literals blanked (newlines kept), so that
    braces and keywords can be found by position."""
    out = list(text)
    i, n = 0, len(text)

    def blank(a, b):
        for k in range(a, b):
            if out[k] != "\n":
                out[k] = " "

    while i < n:
        c = text[i]
        if text.startswith("//", i):
            j = text.find("\n", i)
            j = n if j < 0 else j
            blank(i, j)
            i = j
        elif text.startswith("/*", i):
            depth, j = 1, i + 2
            while j < n and depth:
                if text.startswith("/*", j):
                    depth, j = depth + 1, j + 2
                elif text.startswith("*/", j):
                    depth, j = depth - 1, j + 2
                else:
                    j += 1
            blank(i, j)
            i = j
        elif c == "r" and re.match(r'r#*"', text[i:]) and not (i and (text[i - 1].isalnum() or text[i - 1] == "_")) \
                or c == "b" and re.match(r'br#*"', text[i:]) and not (i and (text[i - 1].isalnum() or text[i - 1] == "_")):
            m = re.match(r'b?r(#*)"', text[i:])
            end = '"' + m.group(1)
            j = text.find(end, i + m.end())
            j = n if j < 0 else j + len(end)
            blank(i, j)
            i = j
        elif c == '"':
            j = i + 1
            while j < n and text[j] != '"':
                j += 2 if text[j] == "\\" else 1
            blank(i, j + 1)
            i = j + 1
        elif c == "'":
            # A char literal ('a', '\n', '\u{..}') or a lifetime ('a); only the former is blanked.
            m = re.match(r"'(\\(u\{[0-9a-fA-F]+\}|x[0-9a-fA-F]{2}|.)|[^\\'])'", text[i:], re.S)
            if m:
                blank(i, i + m.end())
                i += m.end()
            else:
                i += 1
        else:
            i += 1
    return "".join(out)


def generated_ranges(text):
    """Line ranges (1-based, inclusive) of the generated blocks."""
    ranges, start = [], None
    for no, line in enumerate(text.split("\n"), 1):
        if line.startswith("// BEGIN GENERATED"):
            start = no
        elif line.startswith("// END GENERATED") and start is not None:
            ranges.append((start, no))
            start = None
    return ranges


def matching_brace(code, open_at):
    depth = 0
    for k in range(open_at, len(code)):
        if code[k] == "{":
            depth += 1
        elif code[k] == "}":
            depth -= 1
            if depth == 0:
                return k
    return len(code) - 1


def item_end(code, start):
    """End of the item starting at `start`: its matching `}` or its `;`, whichever comes first
    at depth 0."""
    k = start
    while k < len(code):
        if code[k] == ";":
            return k
        if code[k] == "{":
            return matching_brace(code, k)
        k += 1
    return len(code) - 1


def test_ranges(code):
    """Character ranges of the items under `#[cfg(test)]`."""
    ranges = []
    for m in re.finditer(r"#\s*\[\s*cfg\s*\(\s*test\s*\)\s*\]", code):
        ranges.append((m.start(), item_end(code, m.end())))
    return ranges


def functions(path):
    text = open(path, encoding="utf-8").read()
    code = mask(text)
    line_of = [0] * (len(code) + 1)
    no = 1
    for k, ch in enumerate(code):
        line_of[k] = no
        if ch == "\n":
            no += 1
    line_of[len(code)] = no
    skip = test_ranges(code)
    gen = generated_ranges(text)
    for m in re.finditer(r"\bfn\s+([A-Za-z_][A-Za-z0-9_]*)", code):
        at = m.start()
        if any(a <= at <= b for a, b in skip):
            continue
        first = line_of[at]
        if any(a <= first <= b for a, b in gen):
            continue
        # The body: the first `{` after the signature at paren/bracket depth 0 (a `;` first means
        # a declaration without a body, as in a trait).
        depth, k = 0, m.end()
        while k < len(code):
            ch = code[k]
            if ch in "([":
                depth += 1
            elif ch in ")]":
                depth -= 1
            elif depth == 0 and ch == ";":
                k = -1
                break
            elif depth == 0 and ch == "{":
                break
            k += 1
        if k < 0 or k >= len(code):
            continue
        close = matching_brace(code, k)
        yield m.group(1), first, line_of[close] - first + 1


def rust_files(paths):
    for p in paths:
        if os.path.isfile(p):
            yield p
        for root, dirs, files in os.walk(p):
            dirs.sort()
            for f in sorted(files):
                if f.endswith(".rs"):
                    yield os.path.join(root, f)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--max", type=int, default=100, help="longest allowed function, in lines")
    ap.add_argument("paths", nargs="*", default=["src"])
    args = ap.parse_args()
    long = []
    for path in rust_files(args.paths):
        for name, line, length in functions(path):
            if length > args.max:
                long.append((length, path, line, name))
    long.sort(key=lambda t: (-t[0], t[1], t[2]))
    for length, path, line, name in long:
        print(f"{length:5} {path}:{line} {name}")
    if not long:
        print(f"no function over {args.max} lines")
    return 1 if long else 0


if __name__ == "__main__":
    sys.exit(main())
