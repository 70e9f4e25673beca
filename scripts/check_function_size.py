#!/usr/bin/env python3
"""No function of the production code over the line limit (issue 26): clang-tidy's
readability-function-size check (lines including whitespace and comments, as clang counts them) over
every production source in the build's compile_commands.json (not tests/, bench/, fuzz/).

    python3 scripts/check_function_size.py BUILD_DIR [--limit 80] [--jobs N]

Exit 0: every function within the limit; 1: the offenders are listed (file:line function, lines);
77: clang-tidy or the compilation database is missing (CTest reports the test as skipped)."""
import argparse
import concurrent.futures
import json
import os
import re
import shutil
import subprocess
import sys

PRODUCTION = ("mechanization/", "simulator/", "filter/", "observability/", "noise/", "design/", "campaign/",
              "io/", "interop/", "runs/", "report/", "cli/", "python/")
WARNING = re.compile(r"^(?P<file>[^:]+):(?P<line>\d+):\d+: warning: function '(?P<name>[^']+)' exceeds")
NOTE = re.compile(r"note: (?P<lines>\d+) lines including whitespace and comments")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("build_dir")
    parser.add_argument("--limit", type=int, default=80)
    parser.add_argument("--jobs", type=int, default=os.cpu_count() or 1)
    args = parser.parse_args()
    tidy = shutil.which("clang-tidy")
    database = os.path.join(args.build_dir, "compile_commands.json")
    if tidy is None or not os.path.exists(database):
        print(f"check_function_size: skipped: {'clang-tidy is not installed' if tidy is None else database + ' is missing'}")
        return 77
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    with open(database, encoding="utf-8") as f:
        entries = json.load(f)
    files = sorted({os.path.relpath(e["file"], root) for e in entries
                    if os.path.relpath(e["file"], root).startswith(PRODUCTION)})
    if not files:
        print(f"check_function_size: {database} lists no production source")
        return 1
    config = "{CheckOptions: [{key: readability-function-size.LineThreshold, value: %d}]}" % args.limit

    def check(path: str) -> list:
        run = subprocess.run([tidy, "-p", args.build_dir, "--quiet", "-checks=-*,readability-function-size",
                              "-config=" + config, os.path.join(root, path)],
                             capture_output=True, text=True, check=False)
        found, lines = [], run.stdout.splitlines()
        for i, line in enumerate(lines):
            m = WARNING.match(line)
            if m:
                size = next((NOTE.search(l).group("lines") for l in lines[i + 1:i + 6] if NOTE.search(l)), "?")
                found.append(f"{os.path.relpath(m.group('file'), root)}:{m.group('line')} {m.group('name')}: {size} lines")
        return found

    with concurrent.futures.ThreadPoolExecutor(max_workers=args.jobs) as pool:
        offenders = [o for found in pool.map(check, files) for o in found]
    for o in offenders:
        print(o)
    print(f"check_function_size: {len(files)} production sources, {len(offenders)} functions over {args.limit} lines")
    return 1 if offenders else 0


if __name__ == "__main__":
    sys.exit(main())
