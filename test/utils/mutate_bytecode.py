#!/usr/bin/env python3
"""Feeds luisa-opt truncated and bit-flipped bytecode; it must never crash.

Every mutated input must make luisa-opt exit with status 0 (the mutation kept
the module valid) or 1 with an `error:` diagnostic, within a time limit. A
signal (crash), any other status, a missing diagnostic or a hang fails.
"""

import argparse
import concurrent.futures
import os
import random
import subprocess
import sys


def check(luisa_opt, data, label):
    try:
        result = subprocess.run([luisa_opt, "-"], input=data, capture_output=True,
                                timeout=20)
    except subprocess.TimeoutExpired:
        return f"{label}: timed out"
    if result.returncode == 0:
        return None
    if result.returncode != 1:
        return f"{label}: exit status {result.returncode} (crash?)"
    if b"error:" not in result.stderr:
        return f"{label}: failed without a diagnostic"
    return None


def main():
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("luisa_opt")
    parser.add_argument("inputs", nargs="+")
    parser.add_argument("--flips", type=int, default=150,
                        help="bit-flip mutations per input")
    parser.add_argument("--truncations", type=int, default=40,
                        help="truncation points per input")
    parser.add_argument("--seed", type=int, default=20261213)
    parser.add_argument("--save", help="directory to write failing inputs to")
    args = parser.parse_args()

    rng = random.Random(args.seed)
    cases = []
    for path in args.inputs:
        bytecode = subprocess.run([args.luisa_opt, "--emit-bytecode", path],
                                  capture_output=True, check=True).stdout
        name = os.path.basename(path)
        for length in sorted(rng.sample(range(len(bytecode)),
                                        min(args.truncations, len(bytecode)))):
            cases.append((bytecode[:length], f"{name} truncated to {length} bytes"))
        for _ in range(args.flips):
            mutated = bytearray(bytecode)
            for _ in range(rng.choice([1, 1, 2, 4])):
                position = rng.randrange(len(mutated))
                mutated[position] ^= 1 << rng.randrange(8)
            cases.append((bytes(mutated), f"{name} with bits flipped (case {len(cases)})"))

    with concurrent.futures.ThreadPoolExecutor(max_workers=os.cpu_count()) as pool:
        results = list(pool.map(lambda c: check(args.luisa_opt, *c), cases))
    problems = [p for p in results if p]
    if args.save:
        os.makedirs(args.save, exist_ok=True)
        for index, (problem, (data, _)) in enumerate(zip(results, cases)):
            if problem:
                with open(os.path.join(args.save, f"case{index}.lirb"), "wb") as f:
                    f.write(data)
    for problem in problems:
        print(f"FAIL: {problem}")
    print(f"ran {len(cases)} mutated inputs, {len(problems)} failure(s)")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
