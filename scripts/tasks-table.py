#!/usr/bin/env python3
"""The known-answer tasks' table (docs/tasks.md) from the per-seed CSVs of `amr run
--csv` and `amr sweep --csv`: one row per task, difficulty and method, with the known
minimum, the seeds solved (success >= 0.99), the effective dimension, the carried
states of the minimised machine, its fidelity, and the seeds that found the minimum.

    python3 scripts/tasks-table.py results/tasks-*.csv
"""
import csv
import os
import statistics
import sys
import tomllib

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")


def file_lambda(path):
    """The lambda of the scenario behind a CSV without a lambda column: the file
    `tasks-NAME.csv` came from (scenarios/tasks/NAME.toml, or the sweep's base)."""
    name = os.path.basename(path).removesuffix(".csv").removeprefix("tasks-")
    for candidate in (f"scenarios/tasks/{name}.toml", f"scenarios/sweeps/tasks-{name}.toml"):
        full = os.path.join(ROOT, candidate)
        while os.path.exists(full):
            with open(full, "rb") as f:
                t = tomllib.load(f)
            if "lambda" in t.get("train", {}):
                return t["train"]["lambda"]
            if "base" not in t:
                break
            full = os.path.join(os.path.dirname(full), t["base"])
    return float("nan")


def label(row, path):
    """The method as the table names it: PG, or AMR-PG with its lambda and penalty."""
    lam = float(row.get("train.lambda") or file_lambda(path))
    penalty = row.get("train.penalty", "")
    if row["method"] == "pg" or lam == 0.0:
        return "PG"
    name = f"AMR-PG λ={lam:g}"
    return f"{name} ({penalty})" if penalty else name


def task_of(path, row):
    for key in ("tasks.length", "tasks.delay", "tasks.modulo"):
        if row.get(key):
            return f"{path_task(path)} {key.split('.')[1]}={row[key]}"
    return path_task(path)


def path_task(path):
    name = path.rsplit("/", 1)[-1].removesuffix(".csv").removeprefix("tasks-")
    return {"penalty": "repeat-previous delay=1 (penalties)" }.get(name, name)


def main(paths):
    groups = {}
    for path in paths:
        with open(path) as f:
            for row in csv.DictReader(f):
                key = (task_of(path, row), label(row, path))
                groups.setdefault(key, []).append(row)
    print("| task | method | minimum | solved | eff. dims | carried states | fidelity | found the minimum (seeds) |")
    print("|---|---|---:|---:|---:|---:|---:|---|")
    for (task, method), rows in groups.items():
        n = len(rows)
        num = lambda k: [float(r[k]) for r in rows]
        solved = sum(s >= 0.99 for s in num("success"))
        carried = num("carried_states")
        found = [r["seed"] for r in rows if float(r["found_minimum"]) == 1.0]
        print(
            f"| {task} | {method} | {int(float(rows[0]['minimal_states']))} | {solved}/{n} "
            f"| {statistics.mean(num('effective_dims')):.1f} "
            f"| {statistics.median(carried):g} ({min(carried):g}-{max(carried):g}) "
            f"| {statistics.mean(num('machine_fidelity')):.3f} "
            f"| {len(found)}/{n}" + (f": {', '.join(found)}" if found else "") + " |"
        )


if __name__ == "__main__":
    main(sys.argv[1:])
