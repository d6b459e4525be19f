#!/usr/bin/env python3
"""Checks that every valid .lir test module survives text -> bytecode -> text.

For each module (each `// -----` split of a file run with -split-input-file),
prints it with debug info, writes it as bytecode, reads the bytecode back and
prints it again: the two texts must be identical. It also checks that printed
text parses back to itself. Files whose RUN lines expect failures
(-verify-diagnostics, `not`) are skipped: they hold invalid IR on purpose.
"""

import argparse
import pathlib
import subprocess
import sys
import tempfile


def run(cmd, data):
    result = subprocess.run(cmd, input=data, capture_output=True, timeout=60)
    if result.returncode != 0:
        raise RuntimeError(f"{' '.join(map(str, cmd))} failed:\n"
                           f"{result.stderr.decode(errors='replace')}")
    return result.stdout


def modules_of(path):
    text = path.read_text()
    run_lines = [line for line in text.splitlines() if "RUN:" in line]
    if not run_lines:
        return []
    if any("-verify-diagnostics" in line or "not " in line for line in run_lines):
        return []
    if any("-split-input-file" in line for line in run_lines):
        return [chunk for chunk in text.split("// -----") if chunk.strip()]
    return [text]


def main():
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("luisa_opt")
    parser.add_argument("roots", nargs="+", type=pathlib.Path)
    args = parser.parse_args()

    count = 0
    failures = []
    for root in args.roots:
        for path in sorted(root.rglob("*.lir")):
            for index, module in enumerate(modules_of(path)):
                name = f"{path}#{index}"
                source = module.encode()
                try:
                    text = run([args.luisa_opt, "--mlir-print-debuginfo", "-"], source)
                    reprinted = run([args.luisa_opt, "--mlir-print-debuginfo", "-"], text)
                    bytecode = run([args.luisa_opt, "--emit-bytecode", "-"], source)
                    from_bytecode = run([args.luisa_opt, "--mlir-print-debuginfo", "-"],
                                        bytecode)
                except RuntimeError as error:
                    failures.append(f"{name}: {error}")
                    continue
                if not bytecode.startswith(b"ML\xefR"):
                    failures.append(f"{name}: --emit-bytecode did not write MLIR bytecode")
                if reprinted != text:
                    failures.append(f"{name}: printed text does not parse back to itself")
                if from_bytecode != text:
                    failures.append(f"{name}: bytecode round trip changed the module")
                count += 1
    for failure in failures:
        print(f"FAIL: {failure}")
    print(f"round-tripped {count} modules, {len(failures)} failure(s)")
    return 1 if failures or count == 0 else 0


if __name__ == "__main__":
    sys.exit(main())
