"""``stratos-gcs scenario list`` / ``scenario show NAME``: the shipped mission scenarios."""

from __future__ import annotations

import argparse
import json

from shared.cli import add_json


def register(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    p = sub.add_parser("scenario", help="list or show the shipped GPP mission scenarios",
                       epilog="examples:\n  stratos-gcs scenario list\n  stratos-gcs scenario show algorithms_comparison:3")
    s = p.add_subparsers(dest="scenario_command", metavar="ACTION")
    ls = s.add_parser("list", help="shipped scenario names",
                      epilog="example:\n  stratos-gcs scenario list --json")
    add_json(ls, "[{\"name\", \"id\", \"cases\", \"description\"}, ...]")
    ls.set_defaults(func=_list)
    sh = s.add_parser("show", help="validate a scenario and print its YAML with the comments",
                      epilog="example:\n  stratos-gcs scenario show zywiec")
    sh.add_argument("name", help="shipped name (e.g. zywiec, algorithms_comparison:3) or a path")
    add_json(sh, "{\"id\", \"path\", \"validated\", \"scenario\": every validated value, \"yaml\"}")
    sh.set_defaults(func=_show)
    p.set_defaults(func=lambda a: (p.print_help(), 2)[1])


def _list(args: argparse.Namespace) -> int:
    from gcs.gpp.scenario import load_scenario, shipped_scenarios
    rows = []
    for name in shipped_scenarios():
        sc = load_scenario(name)
        rows.append({"name": name, "id": sc.id, "cases": len(sc.cases),
                     "description": sc.description})
    if args.json:
        print(json.dumps(rows, indent=1))
    else:
        for r in rows:
            cases = f" ({r['cases']} cases: {r['name']}:1..{r['cases']})" if r["cases"] else ""
            print(f"{r['name']:<24} {r['id']}{cases}\n{'':<24} {r['description']}")
    return 0


def _show(args: argparse.Namespace) -> int:
    import dataclasses

    from gcs.gpp.scenario import load_scenario, resolve_scenario_path
    sc = load_scenario(args.name)           # validates (and the case number)
    path, _ = resolve_scenario_path(args.name)
    text = path.read_text(encoding="utf-8").rstrip()
    if args.json:
        print(json.dumps({"id": sc.full_id, "path": str(path), "validated": True,
                          "scenario": dataclasses.asdict(sc), "yaml": text}, default=str))
        return 0
    print(f"# {sc.full_id} from {path} (validated; the comments document every chosen value)")
    print(text)
    return 0
