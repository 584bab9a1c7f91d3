#!/usr/bin/env python3
"""Writes the seed corpora of the fuzz targets from the repository's own models.

Usage: fuzz/seeds.py OUT_DIR. Makes OUT_DIR/<target>/seed-* for every target. The models are
the bundled example (examples/), the test fixtures (tests/fixtures/) and the multi-file
fixtures written inline in the engine's tests (raw strings that start with `//- /path`). Only
files of this repository are read. The seeds are made the same way every run (fixed random
seed), so a run's starting corpus does not change between runs.
"""

import os
import random
import re
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

MODEL_TARGETS = ["preprocess", "front_end", "mechanics"]


def read(path):
    with open(path, "rb") as handle:
        return handle.read().decode("utf-8", "replace")


def any_files(folder):
    """The .any files under folder, sorted, main files first."""
    found = []
    for dirpath, _, names in os.walk(os.path.join(ROOT, folder)):
        for name in names:
            if name.lower().endswith(".any"):
                found.append(os.path.join(dirpath, name))
    return sorted(found, key=lambda path: (".main." not in path.lower(), path))


def fixture_of(folder):
    """One fixture text holding every .any file under folder, main file first."""
    parts = []
    base = os.path.join(ROOT, folder)
    for path in any_files(folder):
        relative = os.path.relpath(path, base).replace(os.sep, "/")
        parts.append("//- /m/%s\n%s" % (relative, read(path)))
    return "".join(parts)


def inline_fixtures():
    """The multi-file fixtures written in the Rust tests of the engine and the end-to-end tests."""
    texts = []
    for folder in ["engine", "tests/it", "lsp/src"]:
        for dirpath, _, names in os.walk(os.path.join(ROOT, folder)):
            if "/target" in dirpath:
                continue
            for name in sorted(names):
                if not name.endswith(".rs"):
                    continue
                source = read(os.path.join(dirpath, name))
                for match in re.finditer(r'r#+"(//- /[^\n]*\n.*?)"#', source, re.S):
                    texts.append(match.group(1))
    return texts


def models():
    """Every model seed: folders of several files as one fixture, single files as they are."""
    seeds = [fixture_of("examples/arm2d"), fixture_of("tests/fixtures/arm2d"),
             fixture_of("tests/fixtures/arm_nav")]
    seeds += [read(path) for path in any_files("tests/fixtures/mech")]
    seeds += [read(path) for path in any_files("fuzz/models")]
    seeds += inline_fixtures()
    return seeds


def single_files():
    paths = any_files("examples") + any_files("tests/fixtures") + any_files("fuzz/models")
    return [read(path) for path in paths]


def expressions(texts):
    """Right-hand sides of assignments in the models: seeds of the evaluator."""
    found = []
    for text in texts:
        for match in re.finditer(r"=\s*([^;{}\n][^;\n]*);", text):
            value = match.group(1).strip()
            if value and value not in found:
                found.append(value)
    return found


def write(folder, index, data):
    os.makedirs(folder, exist_ok=True)
    if isinstance(data, str):
        data = data.encode("utf-8")
    with open(os.path.join(folder, "seed-%03d" % index), "wb") as handle:
        handle.write(data)


def main():
    if len(sys.argv) != 2:
        sys.exit("usage: fuzz/seeds.py OUT_DIR")
    out = sys.argv[1]
    rng = random.Random(17)
    model_seeds = models()
    files = single_files()
    for target in MODEL_TARGETS:
        for index, text in enumerate(model_seeds):
            write(os.path.join(out, target), index, text)
    for index, text in enumerate(model_seeds):
        edits = bytes(rng.randrange(256) for _ in range(96))
        write(os.path.join(out, "reanalysis"), index, text.encode("utf-8") + b"\0" + edits)
    for index, text in enumerate(files):
        write(os.path.join(out, "parse"), index, text + "   ")
        # The format target reads its options from the first byte: a space is two spaces of
        # indentation.
        write(os.path.join(out, "format"), index, " " + text)
    values = expressions(files + model_seeds)
    for index in range(0, len(values), 8):
        write(os.path.join(out, "evaluate"), index // 8, "\n".join(values[index:index + 8]))
    for index in range(24):
        write(os.path.join(out, "lsp_messages"), index,
              bytes(rng.randrange(256) for _ in range(64 + 32 * index)))
    uris = ["file:///home/u/m/Main.main.any", "file:///c%3A/Users/u/Main.any",
            "file:///C:/x/y.any", "file://server/share/a%20b.any", "file:///%E2%82%AC.any",
            "untitled:Untitled-1", "file:///a/../b/./c.any?q#f", "C:\\Users\\u\\x.any",
            "/home/u/m/x.any", "//server/share/x.any"]
    for index, uri in enumerate(uris):
        write(os.path.join(out, "uri"), index, uri)


if __name__ == "__main__":
    main()
