#!/usr/bin/env python3
"""Compares two text files number by number (scripts/compare_outputs.sh uses it).

Prints one line: whether the text between the numbers is the same, how many numbers differ and
the largest relative difference |a - b| / max(|a|, |b|) with the place it occurs (token index and
the two values). Exit status 0 always (the shell script decides).
"""
import re
import sys

NUMBER = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?|[-+]?(?:inf|nan)")


def split(text):
    numbers = []
    skeleton = []
    last = 0
    for m in NUMBER.finditer(text):
        skeleton.append(text[last:m.start()])
        numbers.append(m.group(0))
        last = m.end()
    skeleton.append(text[last:])
    return numbers, skeleton


def main():
    with open(sys.argv[1], errors="replace") as f:
        a_text = f.read()
    with open(sys.argv[2], errors="replace") as f:
        b_text = f.read()
    a_numbers, a_skeleton = split(a_text)
    b_numbers, b_skeleton = split(b_text)
    if len(a_numbers) != len(b_numbers):
        print(f"structure differs ({len(a_numbers)} vs {len(b_numbers)} numbers)")
        return
    same_text = a_skeleton == b_skeleton
    worst = 0.0
    where = None
    count = 0
    for i, (x, y) in enumerate(zip(a_numbers, b_numbers)):
        if x == y:
            continue
        count += 1
        try:
            fx, fy = float(x), float(y)
        except ValueError:
            worst, where = float("inf"), (i, x, y)
            continue
        scale = max(abs(fx), abs(fy))
        rel = abs(fx - fy) / scale if scale > 0 else 0.0
        if rel > worst or where is None:
            worst, where = max(worst, rel), (i, x, y)
    text = "same text" if same_text else "TEXT DIFFERS"
    if count == 0:
        print(f"{text}, every number identical")
    else:
        print(f"{text}, {count} of {len(a_numbers)} numbers differ, largest relative difference {worst:.3g}"
              f" (number {where[0]}: {where[1]} vs {where[2]})")


if __name__ == "__main__":
    main()
