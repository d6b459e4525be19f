#!/usr/bin/env python3
"""Seeds a fuzzing corpus with every test module as text and as bytecode."""

import pathlib
import subprocess
import sys


def main():
    luisa_opt, root, out = sys.argv[1], pathlib.Path(sys.argv[2]), pathlib.Path(sys.argv[3])
    out.mkdir(parents=True, exist_ok=True)
    count = 0
    for path in sorted(root.rglob("*.lir")):
        for index, chunk in enumerate(path.read_text().split("// -----")):
            if not chunk.strip():
                continue
            name = f"{path.stem}-{index}"
            (out / f"{name}.lir").write_text(chunk)
            count += 1
            result = subprocess.run([luisa_opt, "--emit-bytecode", "-"], input=chunk.encode(),
                                    capture_output=True)
            if result.returncode == 0:
                (out / f"{name}.lirb").write_bytes(result.stdout)
                count += 1
    print(f"seeded {count} inputs into {out}")


if __name__ == "__main__":
    main()
