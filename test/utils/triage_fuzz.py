#!/usr/bin/env python3
"""Summarizes a fuzzing run and replays its crashes through luisa-opt.

A crash on bytecode input is inside MLIR 19's bytecode reader (our own code
only adds guards around it); luisa-opt must still report it as a located
error. A crash on text input is a bug in Luisa's parser or verifier.
"""

import os
import pathlib
import re
import subprocess
import sys


def main():
    luisa_opt, artifacts, log = sys.argv[1], pathlib.Path(sys.argv[2]), pathlib.Path(sys.argv[3])
    text = log.read_text(errors="replace")
    execs = re.findall(r"#(\d+): cov: (\d+) ft: (\d+)", text)
    if execs:
        last = execs[-1]
        print(f"fuzzing: {last[0]} executions, coverage {last[1]} edges, {last[2]} features")
    crashes = sorted(p for p in artifacts.iterdir() if p.is_file())
    bytecode_crashes = text_crashes = mishandled = 0
    for crash in crashes:
        data = crash.read_bytes()
        is_bytecode = data.startswith(b"ML\xefR")
        if is_bytecode:
            bytecode_crashes += 1
        else:
            text_crashes += 1
            print(f"TEXT-PATH CRASH: {crash}")
        # The sanitized luisa-opt must fail allocations instead of exiting with
        # AddressSanitizer's status 1, as a release build would.
        env = dict(os.environ, ASAN_OPTIONS="detect_leaks=0:allocator_may_return_null=1")
        result = subprocess.run([luisa_opt, str(crash)], capture_output=True, timeout=120,
                                env=env)
        if result.returncode not in (0, 1) or (result.returncode == 1 and b"error:" not in result.stderr):
            mishandled += 1
            print(f"MISHANDLED BY luisa-opt (status {result.returncode}): {crash}")
    print(f"crash inputs: {len(crashes)} ({bytecode_crashes} bytecode, {text_crashes} text); "
          f"luisa-opt mishandled {mishandled}")
    return 1 if text_crashes or mishandled else 0


if __name__ == "__main__":
    sys.exit(main())
