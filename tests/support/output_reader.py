#!/usr/bin/env python3
"""A reader that polls a povstream output directory while a run writes it, as POV-Ray, a movie job
or a web page would, and fails on any file it can see that is not whole.

    output_reader.py DIR... --until FILE [--report FILE]

Every visible file (no component of its path starts with '.': temporaries are dot files) is read
whole with one open and checked:
  *.df3        6-byte header (three big-endian 16-bit sizes); the body is sizes x 1, 2 or 4 bytes
  *.inc, *.pov balanced braces (outside strings and comments), not empty, ends with a newline
  *.png        PNG signature first, IEND chunk last
  manifest.tsv first line a '#' comment, ends with a newline
  *.json       parses as JSON
  *.html       ends with </html> and a newline
A file is checked again when its inode, size or mtime changed. Polling stops once FILE exists (after
one last pass). Exit 0: every version seen was whole; 1: a partial one was seen (each is printed).
"""
import argparse
import json
import os
import struct
import sys
import time

PNG_SIG = b"\x89PNG\r\n\x1a\n"
PNG_IEND = b"\x00\x00\x00\x00IEND\xaeB`\x82"


def check_df3(data):
    if len(data) < 6:
        return "shorter than the 6-byte header (%d bytes)" % len(data)
    nx, ny, nz = struct.unpack(">HHH", data[:6])
    cells = nx * ny * nz
    body = len(data) - 6
    if cells == 0 or body not in (cells, 2 * cells, 4 * cells):
        return "header %dx%dx%d does not match %d body bytes" % (nx, ny, nz, body)
    return None


def check_sdl(data):
    if not data:
        return "empty"
    if not data.endswith(b"\n"):
        return "does not end with a newline (cut off?)"
    depth = 0
    i, n = 0, len(data)
    while i < n:
        c = data[i:i + 1]
        if c == b'"':
            i += 1
            while i < n and data[i:i + 1] != b'"':
                i += 2 if data[i:i + 1] == b"\\" else 1
        elif data[i:i + 2] == b"//":
            while i < n and data[i:i + 1] != b"\n":
                i += 1
        elif data[i:i + 2] == b"/*":
            end = data.find(b"*/", i + 2)
            if end < 0:
                return "unterminated comment"
            i = end + 1
        elif c == b"{":
            depth += 1
        elif c == b"}":
            depth -= 1
            if depth < 0:
                return "a '}' closes nothing at byte %d" % i
        i += 1
    if depth != 0:
        return "%d brace(s) left open" % depth
    return None


def check_png(data):
    if not data.startswith(PNG_SIG):
        return "no PNG signature (%d bytes)" % len(data)
    if not data.endswith(PNG_IEND):
        return "no IEND chunk at the end (%d bytes: truncated)" % len(data)
    return None


def check_manifest(data):
    if not data.startswith(b"#"):
        return "does not start with its '#' header"
    if not data.endswith(b"\n"):
        return "does not end with a newline"
    return None


def check_json(data):
    try:
        json.loads(data.decode("utf-8"))
    except (ValueError, UnicodeDecodeError) as e:
        return "not JSON: %s" % e
    return None


def check_html(data):
    return None if data.rstrip(b"\n").endswith(b"</html>") and data.endswith(b"\n") else "cut off before </html>"


def checker(name):
    if name.endswith(".df3"):
        return "df3", check_df3
    if name.endswith(".inc") or name.endswith(".pov"):
        return "inc", check_sdl
    if name.endswith(".png"):
        return "png", check_png
    if name == "manifest.tsv":
        return "manifest", check_manifest
    if name.endswith(".json"):
        return "json", check_json
    if name.endswith(".html"):
        return "html", check_html
    return None, None


def visible_files(root):
    stack = [root]
    while stack:
        d = stack.pop()
        try:
            entries = list(os.scandir(d))
        except OSError:
            continue
        for e in entries:
            if e.name.startswith("."):
                continue
            try:
                if e.is_dir(follow_symlinks=False):
                    stack.append(e.path)
                elif e.is_file(follow_symlinks=False):
                    yield e.path
            except OSError:
                continue


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("dirs", nargs="+")
    ap.add_argument("--until", required=True, help="stop polling once this file exists")
    ap.add_argument("--report", help="write the counts here as JSON")
    a = ap.parse_args()
    seen = {}
    checked = {}
    bad = []
    passes = 0
    last = False
    while True:
        if os.path.exists(a.until):
            last = True
        passes += 1
        for root in a.dirs:
            for path in visible_files(root):
                kind, check = checker(os.path.basename(path))
                if not check:
                    continue
                try:
                    with open(path, "rb") as f:
                        st = os.fstat(f.fileno())
                        key = (st.st_ino, st.st_size, st.st_mtime_ns)
                        if seen.get(path) == key:
                            continue
                        data = f.read()
                except OSError:
                    continue  # removed between the listing and the open (a lost frame's files)
                seen[path] = key
                checked[kind] = checked.get(kind, 0) + 1
                why = check(data)
                if why:
                    bad.append("%s: %s" % (path, why))
                    print("PARTIAL %s: %s" % (path, why), flush=True)
        if last:
            break
        time.sleep(0.02)
    summary = {"passes": passes, "checked": checked, "partial": len(bad)}
    print("reader: %d passes, checked %s, %d partial" % (passes, checked, len(bad)), flush=True)
    if a.report:
        with open(a.report, "w") as f:
            json.dump(summary, f)
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
